//! The JSON problem reader on mutated committed problems: never a panic; a document that is JSON
//! but not a problem gets an error naming the field; one that reads has finite data.

use ivf_testkit::mutate;
use proptest::prelude::*;

const DOC: &str = include_str!("../../../problems/ivf_reference/ivf_00000.json");

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn mutated_problems_never_panic(
        at in 0usize..100_000,
        byte in any::<u8>(),
        insert in proptest::option::of(prop_oneof![
            Just("NaN"), Just("1e999"), Just("-1e308"), Just("null"), Just("[]"), Just("[1,2]"),
            Just("\"x\""), Just("{}"), Just(","),
        ]),
    ) {
        let text = mutate(DOC, at, byte, insert);
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
            match ivf_qp::io::from_json::<7, 6>(&v) {
                // JSON has no NaN or inf: what reads is finite data.
                Ok(p) => prop_assert!(p.p.iter().chain(p.q.iter()).chain(p.a.iter()).all(|x| x.is_finite())),
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && ["P", "q", "A", "l", "u", "lb", "ub"].iter().any(|f| m.contains(f)), "{}", m);
                }
            }
        }
    }
}
