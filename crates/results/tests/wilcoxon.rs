//! `stats::wilcoxon_p` against scipy's exact test (and its normal approximation above 50
//! differences), on the fixtures `scripts/wilcoxon_fixtures.py` made.

#[test]
fn wilcoxon_p_matches_scipy() {
    let text = include_str!("fixtures/wilcoxon.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert!(cases.len() > 60);
    for c in cases {
        let d: Vec<f64> = c["d"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let want = c["p"].as_f64().unwrap();
        let got = ivf_results::stats::wilcoxon_p(&d);
        assert!(
            (got - want).abs() <= 1e-12 * want.max(1e-300) + 1e-15,
            "n = {} ({}): p {got:e}, scipy {want:e}",
            d.len(),
            c["method"]
        );
    }
}
