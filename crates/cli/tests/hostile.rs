//! The commands under a hostile user: whatever `plan.json`, a cell or a folder name says,
//! nothing outside the sweep folder is written, the job script runs only our command, no input
//! aborts, panics or hangs, a tampered cell is never judged, every setting has a finite range.

use ivf_testkit::fs::{copy_tree, snapshot};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// `ivf args` with a 20 s limit: a command that does not exit by then has hung.
fn ivf(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("ivf runs");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("ivf {args:?}: still running after 20 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = ivf(args);
    assert!(
        o.status.success(),
        "ivf {args:?}: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `ivf args` exits with `code`, its error holding `fragment`; the error text.
fn refused(args: &[&str], code: i32, fragment: &str) -> String {
    let o = ivf(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "ivf {args:?}: {err}");
    assert!(err.contains(fragment), "ivf {args:?}: {err}");
    err
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// An empty scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ivf-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One control step's arguments.
const STEP: [&str; 11] = [
    "step",
    "--q",
    "0,0.5,0,-1.2,0,1,0",
    "--start",
    "0.64,0,0.53",
    "--target",
    "0.5,0.2,0.35,0,0.4,0",
    "--force",
    "5,0,0",
    "--torque",
    "0,0,0",
];

const SMALL: &str = r#"base = "exp2"
seeds = [1]
[set]
subjects = 1
trials = 1
timeout_s = 0.5
[factors]
"beta.k" = [0.0, 0.2]
"#;

/// A planned and run sweep of two cells in `root/sweep`, beside a folder `root/victim` with one
/// file of someone else's.
fn sweep(root: &Path) -> PathBuf {
    let f = root.join("small.toml");
    std::fs::write(&f, SMALL).unwrap();
    let dir = root.join("sweep");
    ok(&["sweep", "plan", &s(&f), "--out", &s(&dir)]);
    ok(&["sweep", "run", &s(&dir)]);
    std::fs::create_dir_all(root.join("victim")).unwrap();
    std::fs::write(root.join("victim/results.json"), "theirs").unwrap();
    dir
}

/// `plan.json` rewritten by `edit`, with its manifest entry updated to match (as a forger
/// would), so that what is tested is the check of the content, not only the hash.
fn forge_plan(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join("plan.json");
    let mut plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    edit(&mut plan);
    let text = serde_json::to_string_pretty(&plan).unwrap() + "\n";
    ivf_testkit::fs::relist(dir, "plan.json", text.as_bytes());
}

fn first_cell(dir: &Path) -> String {
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    plan["cells"][0]["id"].as_str().unwrap().to_string()
}

#[test]
fn a_plan_cannot_name_a_path_outside_its_folder() {
    let root = scratch("ids");
    let dir = sweep(&root);
    let pristine = std::fs::read(dir.join("plan.json")).unwrap();
    let before = snapshot(&root, &dir);
    let absolute = s(&root.join("victim/results"));
    for id in [
        "../../victim/results",
        absolute.as_str(),
        "0123456789ABCDEF",
    ] {
        std::fs::write(dir.join("plan.json"), &pristine).unwrap();
        forge_plan(&dir, |p| p["cells"][0]["id"] = id.into());
        for cmd in ["status", "run", "merge"] {
            refused(&["sweep", cmd, &s(&dir)], 2, "16 lowercase hex digits");
        }
        let out = s(&dir.join("v"));
        refused(
            &["sweep", "verdicts", &s(&dir), "--out", &out],
            2,
            "16 lowercase hex digits",
        );
    }
    // An edit that is not matched in the manifest is caught by the hash alone.
    std::fs::write(dir.join("plan.json"), &pristine).unwrap();
    let text = String::from_utf8(pristine.clone()).unwrap();
    std::fs::write(
        dir.join("plan.json"),
        text.replacen("\"seed\": 1", "\"seed\": 2", 1),
    )
    .unwrap();
    refused(
        &["sweep", "status", &s(&dir)],
        2,
        "changed since `ivf sweep plan`",
    );
    assert_eq!(snapshot(&root, &dir), before);
    assert_eq!(
        std::fs::read_to_string(root.join("victim/results.json")).unwrap(),
        "theirs"
    );
    let _ = std::fs::remove_dir_all(&root);
}

/// A change to a plan's JSON.
type Edit = fn(&mut serde_json::Value);

#[test]
fn labels_are_those_of_the_grid() {
    let root = scratch("labels");
    let dir = sweep(&root);
    let pristine = std::fs::read(dir.join("plan.json")).unwrap();
    let edits: [(&str, Edit); 4] = [
        ("a label", |p| p["cells"][0]["levels"][0] = "0.9".into()),
        ("the factor levels", |p| {
            p["factor_levels"][0][0] = "0.9".into()
        }),
        ("two cells swapped", |p| {
            let c = p["cells"].as_array_mut().unwrap();
            c.swap(0, 1);
        }),
        ("a cell twice", |p| {
            let c = p["cells"].as_array_mut().unwrap();
            let first = c[0].clone();
            c[1]["id"] = first["id"].clone();
        }),
    ];
    for (what, edit) in edits {
        std::fs::write(dir.join("plan.json"), &pristine).unwrap();
        forge_plan(&dir, edit);
        let o = ivf(&["sweep", "merge", &s(&dir)]);
        assert_eq!(o.status.code(), Some(2), "{what}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("plan the sweep again"), "{what}: {err}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_tampered_cell_is_broken_never_skipped_judged_or_overwritten() {
    let root = scratch("tamper");
    let dir = sweep(&root);
    let id = first_cell(&dir);
    let rows = dir.join("cells").join(&id).join("trials.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    // One digit of the first row's time changed: the same size.
    let header = text.lines().next().unwrap();
    let col = header.split(',').position(|h| h == "time_s").unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    let digit = fields[col].find(|c: char| c.is_ascii_digit()).unwrap();
    let old = fields[col].as_bytes()[digit];
    let new = if old == b'9' { b'8' } else { old + 1 };
    fields[col].replace_range(digit..=digit, std::str::from_utf8(&[new]).unwrap());
    lines[1] = fields.join(",");
    let tampered = lines.join("\n") + "\n";
    assert_eq!(tampered.len(), text.len());
    std::fs::write(&rows, &tampered).unwrap();
    let status: serde_json::Value =
        serde_json::from_str(&ok(&["sweep", "status", &s(&dir), "--json"])).unwrap();
    assert_eq!(status["done"], 1, "{status}");
    assert!(
        status["broken"][0].as_str().unwrap().contains(&id),
        "{status}"
    );
    refused(
        &["sweep", "run", &s(&dir)],
        2,
        "do not match their manifests",
    );
    refused(&["sweep", "merge", &s(&dir)], 2, &id);
    let out = s(&dir.join("verdicts"));
    refused(&["sweep", "verdicts", &s(&dir), "--out", &out], 2, &id);
    let text = ok(&["sweep", "verdicts", &s(&dir), "--out", &out, "--partial"]);
    assert!(
        text.contains("left out 1 cells") && text.contains(&id),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("verdicts/verdicts.csv")).unwrap();
    assert!(!csv.contains(&id), "a broken cell is never judged");
    assert_eq!(std::fs::read_to_string(&rows).unwrap(), tampered);
    // A cell folder copied from another cell is not that cell.
    let other = dir.join("cells").join(&id);
    std::fs::rename(&other, root.join("aside")).unwrap();
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    let second = plan["cells"][1]["id"].as_str().unwrap();
    copy_tree(&dir.join("cells").join(second), &other);
    let status = ok(&["sweep", "status", &s(&dir)]);
    assert!(
        status.contains("its manifest is of another cell"),
        "{status}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn one_folder_twice_is_judged_once_or_refused() {
    let root = scratch("twice");
    let dir = sweep(&root);
    let out = s(&root.join("v"));
    let same = format!("{}/../sweep", s(&dir));
    refused(
        &["sweep", "verdicts", &s(&dir), &same, "--out", &out],
        2,
        "given twice",
    );
    // A folder that is not there is an input error too.
    let gone = s(&root.join("gone"));
    refused(
        &["sweep", "verdicts", &s(&dir), &gone, "--out", &out],
        2,
        "expected a sweep folder",
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_second_run_of_a_complete_shard_has_nothing_to_do_and_clears_stale_failures() {
    let root = scratch("again");
    let dir = sweep(&root);
    let id = first_cell(&dir);
    std::fs::create_dir_all(dir.join("failures")).unwrap();
    let record = dir.join("failures").join(format!("{id}.json"));
    std::fs::write(&record, "{\"error\": \"from a run that lost a race\"}").unwrap();
    let text = ok(&["sweep", "run", &s(&dir)]);
    assert!(text.contains("nothing to do"), "{text}");
    assert!(!record.exists(), "the stale failure record is gone");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn job_scripts_say_only_what_we_mean() {
    let root = scratch("slurm");
    let dir = sweep(&root);
    let d = s(&dir);
    ok(&["sweep", "slurm", &d, "--tasks", "2"]);
    // Our own, unchanged script is rewritten; an edited one is not.
    ok(&["sweep", "slurm", &d, "--tasks", "1"]);
    let script = dir.join("sweep.sbatch");
    let mut text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains(&format!("'{d}'")), "{text}");
    text.push_str("echo mine\n");
    std::fs::write(&script, &text).unwrap();
    refused(&["sweep", "slurm", &d, "--tasks", "2"], 2, "changed since");
    // Not UTF-8 and no marker: not ours.
    std::fs::write(&script, [0xff, 0xfe, b'\n', b'x']).unwrap();
    refused(&["sweep", "slurm", &d, "--tasks", "2"], 2, "not written by");
    // A FIFO, a folder or a link is refused without being opened.
    std::fs::remove_file(&script).unwrap();
    mkfifo(&script);
    refused(&["sweep", "slurm", &d, "--tasks", "2"], 2, "FIFO");
    std::fs::remove_file(&script).unwrap();
    std::os::unix::fs::symlink(root.join("victim/results.json"), &script).unwrap();
    refused(&["sweep", "slurm", &d, "--tasks", "2"], 2, "symbolic link");
    std::fs::remove_file(&script).unwrap();
    // A slurm.json that is not our record is not replaced, and status names the file.
    std::fs::write(dir.join("slurm.json"), "{\"tasks\": 0}").unwrap();
    refused(&["sweep", "slurm", &d, "--tasks", "2"], 2, "slurm.json");
    let e = refused(&["sweep", "status", &d], 2, "slurm.json");
    assert!(!e.contains("--shards 0"), "{e}");
    std::fs::remove_file(dir.join("slurm.json")).unwrap();
    // A folder name that would break the script's lines is refused.
    let odd = root.join("inj\ntouch X\n#");
    copy_tree(&dir, &odd);
    refused(&["sweep", "slurm", &s(&odd), "--tasks", "1"], 2, "newline");
    assert!(!odd.join("sweep.sbatch").exists());
    let spaced = root.join("with space");
    copy_tree(&dir, &spaced);
    refused(
        &["sweep", "slurm", &s(&spaced), "--tasks", "1"],
        2,
        "#SBATCH",
    );
    assert_eq!(
        std::fs::read_to_string(root.join("victim/results.json")).unwrap(),
        "theirs"
    );
    let _ = std::fs::remove_dir_all(&root);
}

fn mkfifo(p: &Path) {
    let st = Command::new("mkfifo").arg(p).status().expect("mkfifo runs");
    assert!(st.success());
}

#[test]
fn keys_and_grids_are_bounded() {
    let root = scratch("bounds");
    let f = root.join("deep.toml");
    let key = vec!["a"; 10_000].join(".");
    std::fs::write(
        &f,
        format!("base = \"exp2\"\nseeds = [1]\n[factors]\n\"robot.{key}\" = [1]\n"),
    )
    .unwrap();
    let e = refused(
        &["sweep", "plan", &s(&f), "--out", &s(&root.join("o"))],
        2,
        "at most 16 parts and 256 characters",
    );
    assert!(e.len() < 1000, "the key is shown cut short: {e}");
    let levels: Vec<String> = (0..1000).map(|i| format!("{}.5", i)).collect();
    let mut text = "base = \"exp2\"\nseeds = [1]\n[factors]\n".to_string();
    for k in [
        "beta.k",
        "beta.mu_eps",
        "beta.fade_radius",
        "timeout_s",
        "operator.gentle_force.mean",
        "operator.contact_patience_s.mean",
    ] {
        text += &format!("\"{k}\" = [{}]\n", levels.join(", "));
    }
    std::fs::write(&f, text).unwrap();
    refused(
        &[
            "sweep",
            "plan",
            &s(&f),
            "--out",
            &s(&root.join("o")),
            "--allow-large",
        ],
        2,
        "at most 1000000000 even with --allow-large",
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn inputs_that_are_not_regular_files_are_refused_at_once() {
    let root = scratch("fifo");
    let fifo = root.join("pipe.toml");
    mkfifo(&fifo);
    let p = s(&fifo);
    let out = s(&root.join("o"));
    refused(&["experiment", &p, "--out", &out], 2, "named pipe");
    refused(&["sweep", "plan", &p, "--out", &out], 2, "named pipe");
    let mut args = STEP.to_vec();
    args.extend(["--settings", &p]);
    refused(&args, 2, "named pipe");
    refused(
        &["fk", "--q", "0,0,0,0,0,0,0", "--robot", &p],
        2,
        "named pipe",
    );
    let sweep = root.join("s.toml");
    std::fs::write(&sweep, "base = \"pipe.toml\"\nseeds = [1]\n").unwrap();
    refused(
        &["sweep", "plan", &s(&sweep), "--out", &out],
        2,
        "named pipe",
    );
    // A base names a built-in or a .toml file, and its content is never echoed.
    std::fs::write(&sweep, "base = \"/etc/passwd\"\nseeds = [1]\n").unwrap();
    let e = refused(&["sweep", "plan", &s(&sweep), "--out", &out], 2, ".toml");
    assert!(!e.contains("root:"), "{e}");
    std::fs::write(root.join("secret.toml"), "token: s3cr3t-value\n").unwrap();
    std::fs::write(&sweep, "base = \"secret.toml\"\nseeds = [1]\n").unwrap();
    let e = refused(&["sweep", "plan", &s(&sweep), "--out", &out], 2, "line 1");
    assert!(!e.contains("s3cr3t"), "{e}");
    let e = refused(
        &["experiment", &s(&root.join("secret.toml")), "--out", &out],
        2,
        "line 1",
    );
    assert!(!e.contains("s3cr3t"), "{e}");
    assert!(!root.join("o").exists());
    let _ = std::fs::remove_dir_all(&root);
}

/// exp2 with `line` added to its table `table`, as a file in `root`.
fn exp2_with(root: &Path, name: &str, table: &str, line: &str) -> PathBuf {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../experiments/exp2.toml"
    ))
    .unwrap();
    let text = if base.contains(&format!("\n[{table}]\n")) {
        base.replacen(
            &format!("\n[{table}]\n"),
            &format!("\n[{table}]\n{line}\n"),
            1,
        )
    } else {
        format!("{base}\n[{table}]\n{line}\n")
    };
    let f = root.join(name);
    std::fs::write(&f, text).unwrap();
    f
}

#[test]
fn every_setting_has_a_finite_range_wherever_it_is_read() {
    let root = scratch("settings");
    let out = s(&root.join("o"));
    for (table, line, field) in [
        ("safety", "tcp_speed_limit = inf", "safety.tcp_speed_limit"),
        (
            "safety",
            "tcp_speed_limit = 0.5",
            "exceed_hand_guiding_speed",
        ),
        (
            "safety",
            "step_deadline_us = 1e308",
            "safety.step_deadline_us",
        ),
        ("beta", "k = 1e308", "beta.k"),
        ("beta", "xdot_dmax = 0.3", "beta.xdot_dmax"),
        (
            "ik",
            "manipulability_threshold = 1e308",
            "ik.manipulability_threshold",
        ),
        ("ik", "q_weight = [1e308, 1, 1, 1, 1, 1, 1]", "ik.q_weight"),
        ("ik", "q_weight = [1e-320, 1, 1, 1, 1, 1, 1]", "ik.q_weight"),
        ("ik", "convexify_floor = 1e308", "ik.convexify_floor"),
    ] {
        let f = exp2_with(&root, "e.toml", table, line);
        let e = refused(&["experiment", &s(&f), "--out", &out], 2, field);
        assert!(!e.contains("inf deg") && !e.contains("NaN"), "{e}");
        // The same value as a settings file of `ivf step`.
        let settings = root.join("s.toml");
        std::fs::write(&settings, format!("[{table}]\n{line}\n")).unwrap();
        let settings = s(&settings);
        let mut args = STEP.to_vec();
        args.extend(["--settings", &settings]);
        refused(&args, 2, field);
        // And as a sweep's fixed override.
        let (key, value) = line.split_once(" = ").unwrap();
        let sweep = root.join("sw.toml");
        std::fs::write(
            &sweep,
            format!("base = \"exp2\"\nseeds = [1]\n[set]\n\"{table}.{key}\" = {value}\n"),
        )
        .unwrap();
        refused(&["sweep", "plan", &s(&sweep), "--out", &out], 2, field);
    }
    // The opt-out allows a faster limit, and the manifest records it.
    let f = exp2_with(
        &root,
        "fast.toml",
        "safety",
        "tcp_speed_limit = 0.5\nexceed_hand_guiding_speed = true",
    );
    let text = std::fs::read_to_string(&f)
        .unwrap()
        .replacen("subjects = 10", "subjects = 1", 1)
        .replacen("trials = 3", "trials = 1", 1);
    std::fs::write(&f, text).unwrap();
    ok(&["experiment", &s(&f), "--out", &out, "--no-figures"]);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("o/exp2/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        m["safety_opt_outs"][0], "safety.exceed_hand_guiding_speed",
        "{m}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn claims_are_checked_when_the_experiment_loads() {
    let root = scratch("claims");
    let out = s(&root.join("o"));
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../experiments/exp2.toml"
    ))
    .unwrap();
    for (from, to, says) in [
        (
            "metric = \"time_s\"",
            "metric = \"scheme\"",
            "metric = \"scheme\"",
        ),
        (
            "metric = \"time_s\"",
            "metric = \"success\"",
            "metric = \"success\"",
        ),
        ("margin = 0.1", "margin = 1e308", "margin = 1e308"),
    ] {
        assert!(base.contains(from), "{from}");
        let f = root.join("c.toml");
        std::fs::write(&f, base.replacen(from, to, 1)).unwrap();
        let e = refused(&["experiment", &s(&f), "--out", &out], 2, says);
        assert!(e.contains("claims["), "{e}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn plans_refuse_what_the_build_cannot_run() {
    let root = scratch("build");
    let out = s(&root.join("o"));
    let f = root.join("b.toml");
    std::fs::write(
        &f,
        "base = \"exp2\"\nseeds = [1]\n[factors]\nbackend = [\"qp-osqp\"]\n",
    )
    .unwrap();
    let has_osqp = ok(&["backends"])
        .lines()
        .any(|l| l.starts_with("qp-osqp ") && !l.contains("not in this build"));
    if has_osqp {
        ok(&["sweep", "plan", &s(&f), "--out", &out]);
    } else {
        refused(&["sweep", "plan", &s(&f), "--out", &out], 2, "osqp");
    }
    std::fs::write(&f, "seeds = [1]\n[bench]\nproblems = [\"/etc\"]\n").unwrap();
    refused(
        &["sweep", "plan", &s(&f), "--out", &s(&root.join("p"))],
        2,
        "no .json problem files",
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn loose_ends() {
    // Help written to a full device is a write error.
    let full = std::fs::File::options()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let st = Command::new(env!("CARGO_BIN_EXE_ivf"))
        .arg("--help")
        .stdout(full)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(1));
    // No inf where a number was expected.
    let e = refused(&["fk", "--q", "1e308,0,0,0,0,0,0"], 2, "q1");
    assert!(!e.contains("inf"), "{e}");
    let mut args = STEP.to_vec();
    args[6] = "0.5,0.2,0.35,1e155,0,0";
    let e = refused(&args, 2, "target");
    assert!(!e.contains("NaN") && !e.contains("inf"), "{e}");
    // A workload whose every step is refused exits 1 saying so, and writes nothing.
    let root = scratch("refused");
    let src = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../problems/ivf_reference/ivf_00000.json"
    );
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    doc["metadata"]["force"] = serde_json::json!([1e6, 0.0, 0.0]);
    let w = root.join("w.json");
    std::fs::write(&w, doc.to_string()).unwrap();
    let out = root.join("o");
    refused(
        &[
            "latency",
            "--workload",
            &s(&w),
            "--steps",
            "100",
            "--warmup",
            "0",
            "--out",
            &s(&out),
        ],
        1,
        "refused all 100 steps",
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn two_runs_of_one_shard_both_succeed_and_leave_no_failure() {
    let root = scratch("race");
    let f = root.join("race.toml");
    std::fs::write(
        &f,
        SMALL.replace(
            "\"beta.k\" = [0.0, 0.2]",
            "\"beta.k\" = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]\n\"beta.mu_eps\" = [0.01, 0.02]",
        ),
    )
    .unwrap();
    let dir = root.join("sweep");
    ok(&["sweep", "plan", &s(&f), "--out", &s(&dir)]);
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_ivf"))
            .args(["sweep", "run", &s(&dir), "--threads", "1"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    for o in [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()] {
        assert!(
            o.status.success(),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let status: serde_json::Value =
        serde_json::from_str(&ok(&["sweep", "status", &s(&dir), "--json"])).unwrap();
    assert_eq!(status["done"], 12, "{status}");
    let failures = dir.join("failures");
    assert!(
        !failures.exists() || std::fs::read_dir(&failures).unwrap().next().is_none(),
        "no stale failure record"
    );
    let _ = std::fs::remove_dir_all(&root);
}
