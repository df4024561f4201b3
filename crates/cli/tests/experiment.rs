//! `ivf experiment` end to end: a rerun needs --force and replaces its own folder whole (no stale
//! trajectories), a manifest says which run the files are from, and bad experiment files exit 2
//! naming the field.

use std::process::Command;

fn ivf(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(args)
        .output()
        .expect("the ivf binary runs")
}

#[test]
fn reruns_replace_their_own_files() {
    let out = std::env::temp_dir().join(format!("ivf-exp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let args = [
        "experiment",
        "exp1",
        "--subjects",
        "1",
        "--trials",
        "1",
        "--out",
        o,
    ];
    let r = ivf(&[
        &args[..],
        &["--trajectories", "--seed", "6", "--no-figures"],
    ]
    .concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let exp = out.join("exp1");
    assert_eq!(
        std::fs::read_dir(exp.join("trajectories")).unwrap().count(),
        4
    );
    let m = std::fs::read_to_string(exp.join("manifest.json")).unwrap();
    assert!(
        m.contains("\"seed\": 6") && m.contains("\"rows\": 4"),
        "{m}"
    );
    // A rerun is refused without --force, before any trial runs.
    let r = ivf(&[&args[..], &["--seed", "7"]].concat());
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--force"));
    // With it, the old trajectory files go: they belong to another run.
    let r = ivf(&[&args[..], &["--seed", "7", "--force"]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!exp.join("trajectories").exists());
    let m = std::fs::read_to_string(exp.join("manifest.json")).unwrap();
    assert!(m.contains("\"seed\": 7"), "{m}");
    let csv = std::fs::read_to_string(exp.join("trials.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        5,
        "header + ivf + svf + ivf-nobeta + ivf-nobeta-wait"
    );
    // No staging folder or lock is left behind.
    let hidden = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .count();
    assert_eq!(hidden, 0);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_files_and_overrides_exit_2_naming_the_field() {
    let dir = std::env::temp_dir().join(format!("ivf-exp-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = include_str!("../../../experiments/exp2.toml");
    for (from, to, needle) in [
        (
            "name = \"exp2\"",
            "name = \"../../x\"",
            "name = \"../../x\"",
        ),
        ("timeout_s = 60.0", "timeout_s = 1e16", "timeout_s"),
        (
            "distance_m = 0.55",
            "distance_m = 1e-7",
            "target.distance_m",
        ),
    ] {
        let f = dir.join("e.toml");
        std::fs::write(&f, base.replacen(from, to, 1)).unwrap();
        let r = ivf(&[
            "experiment",
            f.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(r.status.code(), Some(2), "{to}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{to}: {err}");
    }
    let r = ivf(&[
        "experiment",
        "exp1",
        "--subjects",
        "1000000000000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("subjects = 1000000000000"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Panda experiment runs from its URDF (robot path relative to the experiment file), and the
/// manifest names the arm; a robot file that does not load exits 2 naming it.
#[test]
fn an_experiment_runs_on_an_arm_from_its_urdf() {
    let out = std::env::temp_dir().join(format!("ivf-exp-panda-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../experiments/exp2-panda.toml"
    );
    let o = out.to_str().unwrap();
    let r = ivf(&[
        "experiment",
        file,
        "--subjects",
        "1",
        "--trials",
        "1",
        "--out",
        o,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let m = std::fs::read_to_string(out.join("exp2-panda/manifest.json")).unwrap();
    assert!(m.contains("panda (panda_link0 -> panda_hand_tcp)"), "{m}");
    let rows = std::fs::read_to_string(out.join("exp2-panda/trials.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4, "{rows}");
    // A broken robot reference.
    let text = std::fs::read_to_string(file)
        .unwrap()
        .replace("panda_hand_tcp", "panda_nowhere");
    let bad = out.join("bad-panda.toml");
    std::fs::write(
        &bad,
        text.replace(
            "../robots/",
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/"),
        ),
    )
    .unwrap();
    let r = ivf(&["experiment", bad.to_str().unwrap(), "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        e.contains("robot.file") && e.contains("--tip panda_nowhere"),
        "{e}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}
