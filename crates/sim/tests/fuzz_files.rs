//! Parser fuzzing: arbitrary text and mutated valid files given to every file loader (robot,
//! guidance parameters, IK settings, experiment) never panic, and every error says where or what.

use ivf_guidance::GuidanceParams;
use ivf_ik::IkSettings;
use ivf_kinematics::{kuka_lbr_med7_r800, Robot7};
use ivf_sim::Experiment;
use ivf_testkit::mutate;
use proptest::prelude::*;

const ROBOT: &str = include_str!("../../../robots/kuka_lbr_med7_r800.toml");
const EXP2: &str = include_str!("../../../experiments/exp2.toml");
const PARAMS: &str = "c = 0.5\nc_tau = 0.2\ncone_half_angle_deg = 15.0\nd_min = 100.0\nd_max = 3000.0\ncp_rule = \"ungated\"\n";
const IK: &str =
    "period = 0.001\nk = 0.2\nhessian = \"on\"\nmu_rule = \"one-sided\"\ntcp_speed_limit = 0.25\n";

/// Every loader on one text; each error message must be non-empty and point somewhere: a TOML
/// position ("line"), or a named field ("=" or "field" or "missing" or "unknown").
fn load_all(text: &str) -> Result<(), String> {
    let robot = kuka_lbr_med7_r800();
    let says_where = |m: String| {
        let ok = !m.is_empty()
            && [
                "line", "=", "field", "missing", "unknown", "expected", "joints",
            ]
            .iter()
            .any(|k| m.contains(k));
        if ok {
            Ok(())
        } else {
            Err(m)
        }
    };
    if let Err(e) = Robot7::from_toml_str(text) {
        says_where(e.to_string())?;
    }
    if let Err(e) = GuidanceParams::from_toml_str(text) {
        says_where(e.to_string())?;
    }
    match toml::from_str::<IkSettings>(text) {
        Ok(s) => {
            if let Err(e) = s.validate() {
                says_where(e.to_string())?;
            }
        }
        Err(e) => says_where(e.to_string())?,
    }
    if let Err(e) = Experiment::from_toml_str(text, "fuzz", &robot) {
        says_where(e.to_string())?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,400}") {
        prop_assert!(load_all(&text).is_ok(), "{:?}", load_all(&text));
    }

    #[test]
    fn mutated_files_never_panic(
        which in 0usize..4,
        at in 0usize..10_000,
        byte in any::<u8>(),
        insert in proptest::option::of(prop_oneof![
            Just("nan"), Just("inf"), Just("-1e308"), Just("1e308"), Just("\"x\""), Just("[]"),
            Just("="), Just("\n[[joints]]\n"), Just("99999999999999999999"), Just("0.0"),
        ]),
    ) {
        let base = [ROBOT, EXP2, PARAMS, IK][which];
        let text = mutate(base, at, byte, insert);
        let r = load_all(&text);
        prop_assert!(r.is_ok(), "{:?}\n--- text:\n{}", r, text);
    }
}
