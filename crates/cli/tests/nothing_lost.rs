//! Nothing is lost: every case a hostile user tried, with its exit code, a fragment of its message
//! and the files left afterwards (the user's files intact byte for byte).

use assert_cmd::Command;
use predicates::str::contains;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn ivf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ivf"))
}

/// A scratch folder of its own per test, holding a user's file.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ivf-lost-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("thesis.tex"), "\\documentclass{article} my thesis").unwrap();
    d
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let t = p.symlink_metadata().unwrap().file_type();
            if t.is_dir() {
                stack.push(p);
            } else if t.is_file() {
                out.insert(p.clone(), std::fs::read(&p).unwrap());
            } else {
                out.insert(p.clone(), b"<special>".to_vec());
            }
        }
    }
    out
}

/// Run `args` in `cwd`; expect exit `code` with `fragment` on stderr; return stderr.
fn refused(cwd: &Path, args: &[&str], code: i32, fragment: &str) -> String {
    let o = ivf().current_dir(cwd).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(fragment), "{args:?}: {err}");
    err
}

/// A small results folder of ours: one experiment (2 subjects... kept tiny) and its figures.
fn small_results(dir: &Path) {
    ivf()
        .args([
            "experiment",
            "exp2",
            "--subjects",
            "1",
            "--trials",
            "1",
            "--out",
        ])
        .arg(dir)
        .assert()
        .success();
}

#[test]
fn force_never_deletes_what_we_did_not_write() {
    let d = scratch("force");
    small_results(&d.join("results"));
    let before = snapshot(&d);
    for args in [
        &["report", "--from", "results", "--out", ".", "--force"][..],
        &["report", "--from", "results", "--out", "..", "--force"],
        &["export-problems", "--count", "2", "--out", ".", "--force"],
        &[
            "latency",
            "--steps",
            "10",
            "--warmup",
            "0",
            "--out",
            "results/..",
            "--force",
        ],
        &["report", "--from", "results", "--out", "results", "--force"],
        &[
            "report",
            "--from",
            "results/exp2",
            "--out",
            "results",
            "--force",
        ],
        &["report", "--from", "results", "--out", "/", "--force"],
    ] {
        refused(&d, args, 2, "--out");
    }
    assert_eq!(snapshot(&d), before, "every file is where it was");
    // A folder of the user's, even one whose manifest mentions a report, is never replaced.
    let theirs = d.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("manifest.json"), "{\"kind\": \"ivf-report\"}").unwrap();
    std::fs::write(theirs.join("notes.md"), "notes").unwrap();
    let before = snapshot(&d);
    refused(
        &d,
        &["report", "--from", "results", "--out", "theirs"],
        2,
        "not empty",
    );
    refused(
        &d,
        &["report", "--from", "results", "--out", "theirs", "--force"],
        2,
        "not an output of ivf",
    );
    // An output of ours with a file the user added: refused naming the file.
    ivf()
        .current_dir(&d)
        .args(["report", "--from", "results", "--out", "report"])
        .assert()
        .success();
    std::fs::write(d.join("report/my-figure.svg"), "<svg/>").unwrap();
    let before2 = snapshot(&d);
    refused(
        &d,
        &["report", "--from", "results", "--out", "report", "--force"],
        2,
        "my-figure.svg",
    );
    assert_eq!(snapshot(&d), before2);
    // And once the user's file is gone, --force replaces our own report whole.
    std::fs::remove_file(d.join("report/my-figure.svg")).unwrap();
    ivf()
        .current_dir(&d)
        .args(["report", "--from", "results", "--out", "report", "--force"])
        .assert()
        .success();
    for (p, bytes) in &before {
        assert_eq!(std::fs::read(p).unwrap(), *bytes, "{}", p.display());
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_non_folder_output_is_never_replaced() {
    let d = scratch("fifo");
    let fifo = d.join("pipe");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let problems = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../problems/ivf_near_target"
    );
    refused(
        &d,
        &[
            "bench-problems",
            problems,
            "--repeat",
            "1",
            "--out",
            "pipe",
            "--force",
        ],
        2,
        "not a folder",
    );
    refused(
        &d,
        &["latency", "--steps", "10", "--out", "thesis.tex", "--force"],
        2,
        "not a folder",
    );
    assert!(fifo.symlink_metadata().unwrap().file_type().is_fifo());
    assert!(d.join("thesis.tex").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

use std::os::unix::fs::FileTypeExt;

#[test]
fn experiments_own_their_folders_and_leave_everything_else() {
    let d = scratch("experiment");
    let out = d.join("out");
    // The user's things in the results folder, one named like an old output file.
    std::fs::create_dir_all(out.join("exp1.csv/sub")).unwrap();
    std::fs::write(out.join("exp1.csv/sub/data.txt"), "data").unwrap();
    std::fs::write(out.join("notes.txt"), "notes").unwrap();
    let users = snapshot(&out);
    let run = |args: &[&str]| {
        ivf()
            .args([
                "experiment",
                "--subjects",
                "1",
                "--trials",
                "1",
                "--no-figures",
                "--out",
            ])
            .arg(&out)
            .args(args)
            .output()
            .unwrap()
    };
    let r = run(&["exp1"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // An experiment named exp1_timing writes its own folder, never exp1's files.
    let exp1 = snapshot(&out.join("exp1"));
    let f = d.join("exp1_timing.toml");
    let text = include_str!("../../../experiments/exp1.toml").replacen(
        "name = \"exp1\"",
        "name = \"exp1_timing\"",
        1,
    );
    std::fs::write(&f, text).unwrap();
    let r = run(&[f.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(snapshot(&out.join("exp1")), exp1);
    // A rerun without --force is refused before it runs, with a message that names --force.
    let r = run(&["exp1"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--force"));
    // A folder of the user's where an experiment would go is refused, even with --force.
    std::fs::create_dir_all(out.join("exp2")).unwrap();
    std::fs::write(out.join("exp2/mine.csv"), "mine").unwrap();
    let r = run(&["exp2", "--force"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("not an output of ivf"));
    for (p, bytes) in users {
        assert_eq!(std::fs::read(&p).unwrap(), bytes, "{}", p.display());
    }
    assert_eq!(std::fs::read(out.join("exp2/mine.csv")).unwrap(), b"mine");
    // Names that would leave the results folder or take another command's folder.
    for (from, to) in [("exp1_timing", "figures"), ("exp1_timing", ".hidden")] {
        std::fs::write(
            &f,
            include_str!("../../../experiments/exp1.toml").replacen(
                "name = \"exp1\"",
                &format!("name = \"{}\"", from.replace(from, to)),
                1,
            ),
        )
        .unwrap();
        let r = run(&[f.to_str().unwrap()]);
        assert_eq!(r.status.code(), Some(2), "{to}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The folder holds one complete output of ours: every listed file with its size, nothing else.
fn complete(dir: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join("manifest.json")) else {
        return false;
    };
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let listed = m["listing"].as_array().unwrap();
    let files = snapshot(dir);
    files.len() == listed.len() + 1
        && listed.iter().all(|l| {
            files
                .get(&dir.join(l["path"].as_str().unwrap()))
                .is_some_and(|b| b.len() as u64 == l["bytes"].as_u64().unwrap())
        })
}

#[test]
fn a_rerun_killed_at_any_moment_leaves_a_complete_set() {
    let d = scratch("kill");
    let out = d.join("set");
    let export = |seed: &str| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_ivf"));
        c.args([
            "export-problems",
            "--count",
            "40",
            "--seed",
            seed,
            "--force",
            "--out",
        ])
        .arg(&out);
        c
    };
    assert!(export("1").status().unwrap().success());
    let started = std::time::Instant::now();
    let full = export("2").status().unwrap();
    assert!(full.success());
    let run_ms = started.elapsed().as_millis() as u64;
    // SIGKILL at moments spread over a whole run: the folder is always one complete set.
    for k in 0..12u64 {
        let mut child = export(&format!("{}", 3 + k)).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(run_ms * k / 10));
        let _ = child.kill();
        let _ = child.wait();
        assert!(complete(&out), "kill after {} ms", run_ms * k / 10);
    }
    // The next run cleans what the killed ones left.
    assert!(export("99").status().unwrap().success());
    assert!(complete(&out));
    let mut left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["set", "thesis.tex"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn two_runs_into_one_new_folder_never_both_claim_it() {
    let d = scratch("race");
    let spawn = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_ivf"))
            .args(["export-problems", "--count", "20", "--out"])
            .arg(d.join("set"))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let ok = [a.status.success(), b.status.success()];
    assert_eq!(ok.iter().filter(|x| **x).count(), 1, "{ok:?}");
    let loser = if ok[0] { &b } else { &a };
    assert_eq!(loser.status.code(), Some(2));
    assert!(complete(&d.join("set")));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_full_disk_is_an_io_error_exit_1() {
    let d = scratch("full");
    let mnt = d.join("small");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=96k", "tmpfs"])
        .arg(&mnt)
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        mounted,
        "this test mounts a 96 kB tmpfs to fill it and needs root with mount(8); it ran without"
    );
    let o = ivf()
        .args(["export-problems", "--count", "300", "--out"])
        .arg(mnt.join("set"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    let left: Vec<_> = std::fs::read_dir(&mnt).unwrap().collect();
    let _ = std::process::Command::new("umount").arg(&mnt).status();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("No space left") && err.contains("cannot write"),
        "{err}"
    );
    assert!(left.is_empty(), "nothing partial is left on the full disk");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn accepted_input_never_hangs_or_aborts() {
    let d = scratch("bounded");
    let kuka = include_str!("../../../robots/kuka_lbr_med7_r800.toml");
    std::fs::write(d.join("big.toml"), kuka.replacen("d = 0.4", "d = 1e308", 1)).unwrap();
    let q = "0,0.5,0,0.5,0,0.5,0";
    for json in [false, true] {
        let mut c = ivf();
        c.current_dir(&d)
            .args(["fk", "--robot", "big.toml", "--q", q]);
        if json {
            c.arg("--json");
        }
        c.timeout(std::time::Duration::from_secs(20))
            .assert()
            .code(2)
            .stderr(contains("joints[2].d = 1e308"));
    }
    // URDF: an origin near the f64 limit, a revolute joint without limits, deep nesting.
    let urdf = include_str!("../../../robots/kuka_lbr_med7_r800.urdf");
    let huge = urdf.replacen(
        "<origin xyz=\"0 0.0 0.34\"",
        "<origin xyz=\"1.7e308 0.0 0.34\"",
        1,
    );
    assert_ne!(huge, urdf);
    std::fs::write(d.join("huge.urdf"), huge).unwrap();
    ivf()
        .current_dir(&d)
        .args(["fk", "--robot", "huge.urdf", "--q", q])
        .timeout(std::time::Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(contains("at most 1000 m"));
    let deep = format!(
        "<robot name=\"x\">{}{}</robot>",
        "<link name=\"a\">".repeat(20_000),
        "</link>".repeat(20_000)
    );
    std::fs::write(d.join("deep.urdf"), deep).unwrap();
    ivf()
        .current_dir(&d)
        .args(["fk", "--robot", "deep.urdf", "--q", q])
        .timeout(std::time::Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(contains("nested more than 64 deep"));
    let limitless = regex_free_drop_limit(urdf);
    std::fs::write(d.join("limitless.urdf"), limitless).unwrap();
    ivf()
        .current_dir(&d)
        .args(["fk", "--robot", "limitless.urdf", "--q", q])
        .assert()
        .code(2)
        .stderr(contains("without <limit"));
    // An experiment whose steps would not fit in memory is refused up front.
    let exp = include_str!("../../../experiments/exp2.toml")
        .replacen("[ik]\n", "[loop]\nperiod = 1e-5\n\n[ik]\n", 1)
        .replacen("timeout_s = 60.0", "timeout_s = 3600", 1);
    std::fs::write(d.join("long.toml"), exp).unwrap();
    ivf()
        .current_dir(&d)
        .args(["experiment", "long.toml", "--out", "o"])
        .timeout(std::time::Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(contains("control steps per trial"));
    // A figure input of 1e308.
    small_results(&d.join("r"));
    let rows = std::fs::read_to_string(d.join("r/exp2/profiles.csv")).unwrap();
    let mut lines: Vec<String> = rows.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
    cells[3] = "1e308".into();
    lines[1] = cells.join(",");
    let text = lines.join("\n") + "\n";
    std::fs::write(d.join("r/exp2/profiles.csv"), &text).unwrap();
    let report = || {
        ivf()
            .current_dir(&d)
            .args(["report", "--from", "r", "--out", "rep"])
            .timeout(std::time::Duration::from_secs(20))
            .assert()
            .code(2)
    };
    // Changed behind its manifest's back: refused as such; listed anew (forged): the value is.
    report().stderr(contains(
        "profiles.csv: changed since its manifest was written",
    ));
    ivf_testkit::fs::relist(&d.join("r/exp2"), "profiles.csv", text.as_bytes());
    report().stderr(contains("= 1e308: expected at most 1e9"));
    let _ = std::fs::remove_dir_all(&d);
}

/// The KUKA URDF with the first revolute joint's `<limit .../>` removed.
fn regex_free_drop_limit(urdf: &str) -> String {
    let k = urdf.find("type=\"revolute\"").unwrap();
    let a = k + urdf[k..].find("<limit").unwrap();
    let b = a + urdf[a..].find("/>").unwrap() + 2;
    format!("{}{}", &urdf[..a], &urdf[b..])
}

#[test]
fn input_is_read_strictly_and_shown_short() {
    let d = scratch("strict");
    let exp = include_str!("../../../experiments/exp2.toml");
    for (from, to, fragment) in [
        (
            "[ik]\n",
            "[ik]\nq_weight = [1, 1, 1, 1, 1, 1, 1, 1]\n",
            "invalid length 8, expected exactly 7 numbers",
        ),
        (
            "q0 = [-0.5, 0.7, 0.0, -1.3, 0.0, 1.1, 0.0]",
            "q0 = [-0.5, 0.7, 0.0, -1.3, 0.0, 1.1, 0.0, 0.0]",
            "invalid length 8",
        ),
        (
            "rotation_deg = 90.0",
            "rotation_deg = -1e300",
            "rotation_deg = -1e300: expected",
        ),
    ] {
        assert!(exp.contains(from), "{from}");
        std::fs::write(d.join("e.toml"), exp.replacen(from, to, 1)).unwrap();
        let e = refused(&d, &["experiment", "e.toml", "--out", "o"], 2, fragment);
        assert!(e.len() < 600, "{e}");
    }
    let e = refused(
        &d,
        &["fk", "--q", "1e308,0,0,0,0,0,0"],
        2,
        "q1) = 1e308 rad",
    );
    assert!(e.len() < 200, "{e}");
    // Reading outside --from, a --from that does not exist.
    refused(
        &d,
        &["report", "--from", "/nonexistent", "--out", "x"],
        2,
        "no such folder",
    );
    std::fs::create_dir_all(d.join("results")).unwrap();
    refused(
        &d,
        &[
            "report", "--from", "results", "--exp2", "/etc", "--out", "x",
        ],
        2,
        "--exp2",
    );
    // IK settings errors name their file.
    std::fs::write(d.join("ik.toml"), "period = 5.0\n").unwrap();
    refused(
        &d,
        &[
            "step",
            "--q",
            "0,0.5,0,-1,0,1,0",
            "--start",
            "0.5,0,0.5",
            "--target",
            "0.5,0.2,0.4,0,0,0.5",
            "--force",
            "1,0,0",
            "--torque",
            "0,0,0",
            "--settings",
            "ik.toml",
        ],
        2,
        "ik.toml",
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_non_utf8_output_path_is_handled() {
    use std::os::unix::ffi::OsStrExt;
    let d = scratch("utf8");
    let name = std::ffi::OsStr::from_bytes(b"out-\xff");
    let o = ivf()
        .current_dir(&d)
        .args(["export-problems", "--count", "2", "--out"])
        .arg(name)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = std::fs::read_to_string(d.join(name).join("manifest.json")).unwrap();
    assert!(m.contains("out-\u{fffd}"), "{m}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn latency_reads_exported_folders_and_refuses_twice_the_same_row() {
    let d = scratch("latency");
    ivf()
        .current_dir(&d)
        .args(["export-problems", "--count", "4", "--out", "set"])
        .assert()
        .success();
    ivf()
        .current_dir(&d)
        .args([
            "latency",
            "--workload",
            "set",
            "--steps",
            "50",
            "--warmup",
            "0",
            "--out",
            "lat",
        ])
        .assert()
        .success();
    let csv = std::fs::read_to_string(d.join("lat/latency.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().contains("refused_steps"),
        "{csv}"
    );
    refused(
        &d,
        &[
            "latency",
            "--backend",
            "classical",
            "--backend",
            "classical",
            "--steps",
            "10",
            "--out",
            "lat2",
        ],
        2,
        "given twice",
    );
    assert!(!d.join("lat2").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_problem_near_the_f64_limit_is_not_reported_found() {
    let d = scratch("huge-q");
    let set = d.join("set");
    std::fs::create_dir_all(&set).unwrap();
    let src = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../problems/ivf_reference/ivf_00000.json"
    );
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    doc["q"][0] = serde_json::json!(1e308);
    std::fs::write(set.join("huge.json"), doc.to_string()).unwrap();
    ivf()
        .current_dir(&d)
        .args([
            "bench-problems",
            "set",
            "--repeat",
            "1",
            "--cold-only",
            "--out",
            "rows",
        ])
        .assert()
        .success();
    let rows = std::fs::read_to_string(d.join("rows/results.csv")).unwrap();
    let row = rows.lines().nth(1).unwrap();
    let found = row.split(',').nth(4).unwrap();
    assert!(found == "false" || !row.contains("inf"), "{row}");
    let _ = std::fs::remove_dir_all(&d);
}
