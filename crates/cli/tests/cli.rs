//! Exit codes (0 success, 1 failed check or write error, 2 bad input) and the messages of the
//! hardening cases, so that a regression shows.

use assert_cmd::Command;
use predicates::prelude::*;
use predicates::str::contains;

fn ivf() -> Command {
    Command::cargo_bin("ivf").expect("the ivf binary")
}

const Q: &str = "0.1,0.6,-0.2,-1.2,0.3,0.8,0.1";
const STATE: [&str; 8] = [
    "--start",
    "0.4,0,0.8",
    "--target",
    "0.6,0.1,0.6,0,0.5,0",
    "--force",
    "5,0,-2",
    "--torque",
    "0,0.1,0",
];

#[test]
fn good_input_exits_0() {
    ivf()
        .args(["fk", "--q", Q])
        .assert()
        .success()
        .stdout(contains("position"));
    ivf()
        .args(["step", "--q", Q])
        .args(STATE)
        .assert()
        .success()
        .stdout(contains("qdot"));
    ivf()
        .arg("backends")
        .assert()
        .success()
        .stdout(contains("qp-goldfarb-idnani"));
}

/// `ivf CMD --q Q <STATE with entry k replaced by value>` must exit 2 with `needle` on stderr.
fn refused(cmd: &str, k: usize, value: &'static str, needle: &str) {
    let mut state = STATE;
    state[k] = value;
    ivf()
        .args([cmd, "--q", Q])
        .args(state)
        .assert()
        .code(2)
        .stderr(contains(needle.to_string()));
}

#[test]
fn bad_input_exits_2_naming_the_value() {
    ivf()
        .args(["fk", "--q", "0,0,0"])
        .assert()
        .code(2)
        .stderr(contains("expected 7"));
    ivf()
        .args(["fk", "--q", "0,0,0,2.2,0,0,0"])
        .assert()
        .code(2)
        .stderr(contains("A4"));
    refused("inspect", 3, "0.6,0.1,0.6,1e155,0,0", "target rotation");
    refused("step", 5, "1e12,0,0", "|force|");
    refused("step", 1, "1.7e308,0,0", "fixture start");
    refused("step", 5, "5,nan,0", "force");
    ivf()
        .args(["step", "--q", Q, "--backend", "qp-magic"])
        .args(STATE)
        .assert()
        .code(2);
}

#[test]
fn ik_settings_file_and_command_line() {
    // An option not given leaves the file's value; one given overrides it.
    let dir = std::env::temp_dir().join(format!("ivf-cli-ik-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("ik.toml");
    std::fs::write(&f, "[ik]\nhessian = \"analytic\"\n").unwrap();
    let out = ivf()
        .args([
            "step",
            "--q",
            Q,
            "--json",
            "--settings",
            f.to_str().unwrap(),
        ])
        .args(STATE)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let on = v["qp"]["P"].clone();
    let out = ivf()
        .args([
            "step",
            "--q",
            Q,
            "--json",
            "--hessian",
            "off",
            "--settings",
            f.to_str().unwrap(),
        ])
        .args(STATE)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_ne!(
        on, v["qp"]["P"],
        "--hessian off must override the file's hessian = on"
    );
    std::fs::write(&f, "period = 5.0\n").unwrap();
    ivf()
        .args(["step", "--q", Q, "--settings", f.to_str().unwrap()])
        .args(STATE)
        .assert()
        .code(2)
        .stderr(contains("period"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `ivf step --json` with extra arguments: its qdot.
fn step_qdot(extra: &[&str]) -> Vec<f64> {
    let out = ivf()
        .args(["step", "--q", Q, "--json"])
        .args(STATE)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let flat = |x: &serde_json::Value| -> Vec<f64> {
        match x {
            serde_json::Value::Array(a) => a
                .iter()
                .flat_map(|y| match y {
                    serde_json::Value::Array(b) => b.iter().map(|z| z.as_f64().unwrap()).collect(),
                    z => vec![z.as_f64().unwrap()],
                })
                .collect(),
            _ => panic!("qdot: {x}"),
        }
    };
    flat(&v["qdot"])
}

#[test]
fn step_takes_the_scheme_and_svf_mode() {
    let out = ivf().args(["fk", "--q", Q, "--json"]).output().unwrap();
    let fk: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let row = |i: usize| -> Vec<f64> {
        fk["jacobian"][i]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let twist = |qdot: &[f64]| -> Vec<f64> {
        (0..6)
            .map(|i| row(i).iter().zip(qdot).map(|(a, b)| a * b).sum())
            .collect()
    };
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let ivf_qdot = step_qdot(&[]);
    assert_eq!(
        ivf_qdot,
        step_qdot(&["--scheme", "ivf"]),
        "ivf is the default"
    );
    // S-VF in translation mode does not turn the tool; in rotation mode it does.
    let t = twist(&step_qdot(&["--scheme", "svf"]));
    assert!(
        norm(&t[..3]) > 1e-3 && norm(&t[3..]) < 1e-9,
        "svf translate: {t:?}"
    );
    let r = twist(&step_qdot(&["--scheme", "svf", "--svf-mode", "rotate"]));
    assert!(norm(&r[3..]) > 1e-3, "svf rotate: {r:?}");
    assert_ne!(ivf_qdot, step_qdot(&["--scheme", "adm"]));
    ivf()
        .args(["step", "--q", Q, "--scheme", "nope"])
        .args(STATE)
        .assert()
        .code(2)
        .stderr(contains("nope"));
}

#[test]
fn write_errors_exit_1() {
    // assert_cmd captures stdout, so this one runs the binary with stdout on /dev/full directly.
    let Ok(full) = std::fs::File::options().write(true).open("/dev/full") else {
        return; // not a Linux machine
    };
    let bin = assert_cmd::cargo::cargo_bin("ivf");
    let out = std::process::Command::new(bin)
        .args(["fk", "--q", Q, "--json"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot write"));
}

#[test]
fn export_refuses_a_non_empty_folder() {
    let dir = std::env::temp_dir().join(format!("ivf-cli-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    ivf()
        .args(["export-problems", "--count", "4", "--out", d])
        .assert()
        .success();
    assert!(dir.join("manifest.json").exists() && dir.join("ivf_00003.json").exists());
    ivf()
        .args(["export-problems", "--count", "2", "--out", d])
        .assert()
        .code(2)
        .stderr(contains("--force"));
    ivf()
        .args(["export-problems", "--count", "2", "--out", d, "--force"])
        .assert()
        .success();
    assert!(
        !dir.join("ivf_00003.json").exists(),
        "a forced export replaces the set whole"
    );
    ivf()
        .args(["export-problems", "--count", "1000000000000", "--out", d])
        .assert()
        .code(2)
        .stderr(contains("--count"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_pipe_ends_quietly() {
    use std::process::Stdio;
    let bin = assert_cmd::cargo::cargo_bin("ivf");
    let mut child = std::process::Command::new(bin)
        .args(["fk", "--q", Q, "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before the answer is written
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn overrides_are_named_as_what_they_set() {
    ivf()
        .args([
            "experiment",
            "exp1",
            "--subjects",
            "0",
            "--out",
            "/tmp/ivf-never-written",
        ])
        .assert()
        .code(2)
        .stderr(contains("subjects = 0"))
        .stderr(predicates::str::contains("trials").not());
}

/// `--robot` takes a URDF with `--base`/`--tip`; a bad URDF exits 2 naming the element.
#[test]
fn urdf_robots_load_and_bad_ones_exit_2() {
    let panda = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/franka_panda.urdf"
    );
    let q = "0,-0.3,0,-2.2,0,1.9,0.785";
    ivf()
        .args([
            "fk",
            "--robot",
            panda,
            "--tip",
            "panda_link8",
            "--json",
            "--q",
            q,
        ])
        .assert()
        .success()
        .stdout(contains("\"panda_joint7\""));
    ivf()
        .args(["fk", "--robot", panda, "--q", q])
        .assert()
        .code(2)
        .stderr(contains("several leaf links").and(contains("panda_hand_tcp")));
    ivf()
        .args(["fk", "--tip", "panda_link8", "--q", q])
        .assert()
        .code(2)
        .stderr(contains("--robot"));
    let dir = std::env::temp_dir().join(format!("ivf-cli-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name=\"x\"><link name=\"a\"/>").unwrap();
    ivf()
        .args(["fk", "--robot", bad.to_str().unwrap(), "--q", q])
        .assert()
        .code(2)
        .stderr(contains("bad.urdf"));
    let kuka = include_str!("../../../robots/kuka_lbr_med7_r800.urdf");
    std::fs::write(
        &bad,
        kuka.replacen("type=\"revolute\"", "type=\"prismatic\"", 1),
    )
    .unwrap();
    ivf()
        .args(["step", "--robot", bad.to_str().unwrap(), "--q", Q])
        .args(STATE)
        .assert()
        .code(2)
        .stderr(contains("joint A1").and(contains("Prismatic")));
    std::fs::remove_dir_all(&dir).unwrap();
}
