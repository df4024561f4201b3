//! `ivf latency` end to end: the JSON keys it promises, the files it writes, and refusals.

use std::process::Command;

fn ivf(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(args)
        .output()
        .expect("the ivf binary runs")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ivf-latency-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn json_rows_and_files() {
    let out = scratch("json");
    let o = ivf(&[
        "latency",
        "--backend",
        "qp-goldfarb-idnani",
        "--backend",
        "classical",
        "--hessian",
        "off",
        "--hessian",
        "analytic",
        "--steps",
        "3000",
        "--warmup",
        "100",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v.as_array().unwrap();
    // Two Hessian options for the QP back-end, one row for the projector (it has no Hessian).
    assert_eq!(rows.len(), 3);
    for r in rows {
        for key in [
            "backend",
            "gradient",
            "hessian",
            "steps",
            "mean_us",
            "p50_us",
            "p90_us",
            "p99_us",
            "p999_us",
            "p9999_us",
            "max_us",
            "over_budget",
            "over_10us",
        ] {
            assert!(r.get(key).is_some(), "{key} missing in {r}");
        }
        assert_eq!(r["steps"], 3000);
        assert!(r["p50_us"].as_f64().unwrap() <= r["max_us"].as_f64().unwrap());
    }
    let csv = std::fs::read_to_string(out.join("latency.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.lines().next().unwrap().contains("commit,machine"));
    let hgrm: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "hgrm"))
        .collect();
    assert_eq!(hgrm.len(), 3);
    assert!(out.join("manifest.json").exists());
    // A second run into the same folder is refused without --force.
    let o = ivf(&["latency", "--steps", "10", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    let _ = std::fs::remove_dir_all(&out);
    // Pinned to one core, the rows and the manifest still name the machine alike (read before
    // pinning narrows the cores the process sees).
    let pinned = out.with_extension("pinned");
    let _ = std::fs::remove_dir_all(&pinned);
    let o = ivf(&[
        "latency",
        "--steps",
        "10",
        "--pin",
        "0",
        "--out",
        pinned.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(pinned.join("latency.csv")).unwrap();
    let row_machine = csv
        .lines()
        .nth(1)
        .unwrap()
        .rsplit(',')
        .next()
        .unwrap()
        .to_string();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(pinned.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["machine"], row_machine.as_str());
    let _ = std::fs::remove_dir_all(&pinned);
}

#[test]
fn bad_values_are_named() {
    let out = scratch("bad");
    let o = ivf(&["latency", "--steps", "0", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--steps 0"));
    let o = ivf(&["latency", "--budget-us=-1", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--budget-us -1"));
    let o = ivf(&[
        "latency",
        "--workload",
        "/nonexistent",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent"));
    let o = ivf(&["latency", "--pin", "9999", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--pin 9999"));
    assert!(!out.exists(), "a refused run writes nothing");
}

#[test]
fn exported_problems_are_a_workload() {
    let out = scratch("file");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../problems/ivf_reference");
    let o = ivf(&[
        "latency",
        "--workload",
        dir,
        "--steps",
        "2000",
        "--warmup",
        "10",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["steps"], 2000);
    let _ = std::fs::remove_dir_all(&out);
}
