//! `ivf stress` finds nothing that must not happen, and really injects its faults.

use std::process::Command;

#[test]
fn faults_are_injected_and_every_must_be_zero_count_is_zero() {
    let o = Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args([
            "stress",
            "--steps",
            "20000",
            "--seed",
            "3",
            "--backend",
            "qp-goldfarb-idnani",
            "--backend",
            "classical",
            "--backend",
            "qp-clarabel",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for r in v.as_array().unwrap() {
        for key in [
            "nan_outputs",
            "over_velocity_limit",
            "over_tcp_speed_limit",
            "moved_without_contact",
        ] {
            assert_eq!(r[key], 0, "{key}: {r}");
        }
        assert_eq!(r["solver_failures"], r["held_after_failure"], "{r}");
        assert!(r["injected_solver_faults"].as_u64().unwrap() > 50, "{r}");
        assert!(r["refused"].as_u64().unwrap() > 1000, "{r}");
        assert_eq!(r["refused_fixtures"], 1, "the start-at-target fixture");
        assert!(r["max_cone_violation_mm"].as_f64().unwrap() < 0.5, "{r}");
    }
}
