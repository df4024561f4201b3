//! Random sweep files and random changes to a sweep folder (its plan, cells, failure records
//! and folders) fed to plan, status, run, merge and verdicts: no panic, every refusal an input
//! or I/O error (exit 2 or 1), and nothing outside the sweep folder written or changed.

use ivf_harness::sweep::{merge, run, verdict, Plan, Shard, Status, Sweep};
use ivf_testkit::fs::{copy_tree, snapshot};
use proptest::prelude::*;
use sha2::{Digest, Sha256};
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const SMALL: &str = r#"base = "exp2"
seeds = [1]
[set]
subjects = 1
trials = 1
timeout_s = 0.3
[factors]
"beta.k" = [0.0, 0.2]
"#;

/// A planned and complete sweep, made once: each case works on a copy.
fn template() -> &'static Path {
    static T: OnceLock<PathBuf> = OnceLock::new();
    T.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("ivf-tamper-template-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let f = root.join("small.toml");
        std::fs::write(&f, SMALL).unwrap();
        let dir = root.join("sweep");
        let (s, text) = Sweep::load(&f).unwrap();
        let cells = s.cells(false).unwrap();
        Plan::new(&s, &text, "small.toml", cells)
            .write(&dir)
            .unwrap();
        let r = run::run_shard(&dir, Shard::ALL, 1, &|_, _| {}).unwrap();
        assert_eq!(r.ran.len(), 2, "{r:?}");
        dir
    })
}

fn sha_hex(b: &[u8]) -> String {
    Sha256::digest(b)
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect()
}

/// Rewrite `plan.json`'s manifest entry to match its bytes (a forger's move).
fn rehash_plan(dir: &Path) {
    let bytes = std::fs::read(dir.join("plan.json")).unwrap();
    let m = dir.join("manifest.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&m).unwrap()).unwrap();
    for l in v["listing"].as_array_mut().unwrap() {
        if l["path"] == "plan.json" {
            l["bytes"] = bytes.len().into();
            l["sha256"] = sha_hex(&bytes).into();
        }
    }
    std::fs::write(&m, v.to_string()).unwrap();
}

/// Values a hostile plan might hold.
fn hostile_value() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        Just(serde_json::json!("../../victim/results")),
        Just(serde_json::json!("/tmp/ivf-elsewhere")),
        Just(serde_json::json!("0123456789abcdef")),
        Just(serde_json::json!("0.9")),
        Just(serde_json::json!("")),
        Just(serde_json::json!("a\nb")),
        Just(serde_json::json!(1e308)),
        Just(serde_json::json!(-1)),
        Just(serde_json::json!(u64::MAX)),
        Just(serde_json::json!(null)),
        Just(serde_json::json!([])),
        Just(serde_json::json!({})),
        "[a-z0-9./]{0,24}".prop_map(serde_json::Value::from),
    ]
}

/// Where in `plan.json` a value is replaced.
const FIELDS: [&str; 12] = [
    "/cells/0/id",
    "/cells/1/id",
    "/cells/0/levels/0",
    "/cells/1/index/0",
    "/cells/0/seed",
    "/factors/0",
    "/factor_levels/0/1",
    "/seeds/0",
    "/resolved_base",
    "/sweep",
    "/kind",
    "/base",
];

#[derive(Clone, Debug)]
enum Change {
    /// A cell's id replaced by a path (`@VICTIM` stands for the victim's folder), the manifest
    /// updated to match.
    Id(usize, String),
    /// A field of the plan replaced; the manifest updated to match or not.
    Field(usize, serde_json::Value, bool),
    /// One byte of the plan changed.
    PlanByte(usize, u8, bool),
    /// One byte of a cell's file changed (cell, file, position, byte).
    CellByte(usize, usize, usize, u8),
    /// A cell's file replaced by a link to the victim's file.
    CellLink(usize, usize),
    /// A cell's folder removed (so a run has work to do).
    CellGone(usize),
    /// `failures/` or `cells/` or `merged/` made a link to the victim's folder.
    FolderLink(usize),
    /// A failure record of garbage for a cell.
    Failure(usize, Vec<u8>),
}

fn change() -> impl Strategy<Value = Change> {
    let id = prop_oneof![
        Just("../../victim/results".to_string()),
        Just("@VICTIM/results".to_string()),
        Just("../victim/x".to_string()),
        Just("0123456789abcde/".to_string()),
        "[0-9a-f]{16}",
        "[0-9a-zA-Z./]{0,20}",
    ];
    prop_oneof![
        3 => (0..2usize, id).prop_map(|(c, id)| Change::Id(c, id)),
        1 => (0..FIELDS.len(), hostile_value(), any::<bool>())
            .prop_map(|(f, v, r)| Change::Field(f, v, r)),
        1 => (any::<usize>(), any::<u8>(), any::<bool>())
            .prop_map(|(i, b, r)| Change::PlanByte(i, b, r)),
        1 => (0..2usize, 0..4usize, any::<usize>(), any::<u8>())
            .prop_map(|(c, f, i, b)| Change::CellByte(c, f, i, b)),
        1 => (0..2usize, 0..4usize).prop_map(|(c, f)| Change::CellLink(c, f)),
        1 => (0..2usize).prop_map(Change::CellGone),
        1 => (0..3usize).prop_map(Change::FolderLink),
        1 => (0..2usize, proptest::collection::vec(any::<u8>(), 0..40))
            .prop_map(|(c, b)| Change::Failure(c, b)),
    ]
}

const CELL_FILES: [&str; 4] = ["trials.csv", "profiles.csv", "timing.csv", "manifest.json"];

fn cell_ids(dir: &Path) -> Vec<String> {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(template().join("plan.json")).unwrap()).unwrap();
    let _ = dir;
    v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap().to_string())
        .collect()
}

fn apply(dir: &Path, victim: &Path, c: &Change) {
    let ids = cell_ids(dir);
    let plan = dir.join("plan.json");
    match c {
        Change::Id(cell, id) => {
            let id = id.replace("@VICTIM", &victim.display().to_string());
            let Ok(bytes) = std::fs::read(&plan) else {
                return;
            };
            let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(&bytes) else {
                return;
            };
            if let Some(slot) = v.pointer_mut(&format!("/cells/{cell}/id")) {
                *slot = id.into();
            }
            std::fs::write(&plan, serde_json::to_string_pretty(&v).unwrap()).unwrap();
            rehash_plan(dir);
        }
        Change::Field(f, value, rehash) => {
            let Ok(bytes) = std::fs::read(&plan) else {
                return;
            };
            let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(&bytes) else {
                return;
            };
            if let Some(slot) = v.pointer_mut(FIELDS[*f]) {
                *slot = value.clone();
            }
            std::fs::write(&plan, serde_json::to_string_pretty(&v).unwrap()).unwrap();
            if *rehash {
                rehash_plan(dir);
            }
        }
        Change::PlanByte(i, b, rehash) => {
            let Ok(mut bytes) = std::fs::read(&plan) else {
                return;
            };
            if bytes.is_empty() {
                return;
            }
            let k = i % bytes.len();
            bytes[k] = *b;
            std::fs::write(&plan, bytes).unwrap();
            if *rehash {
                rehash_plan(dir);
            }
        }
        Change::CellByte(cell, f, i, b) => {
            let p = dir.join("cells").join(&ids[*cell]).join(CELL_FILES[*f]);
            if let Ok(mut bytes) = std::fs::read(&p) {
                if !bytes.is_empty() {
                    let k = i % bytes.len();
                    bytes[k] = *b;
                    std::fs::write(&p, bytes).unwrap();
                }
            }
        }
        Change::CellLink(cell, f) => {
            let p = dir.join("cells").join(&ids[*cell]).join(CELL_FILES[*f]);
            if p.symlink_metadata().is_ok() {
                let _ = std::fs::remove_file(&p);
                std::os::unix::fs::symlink(victim.join("results.json"), &p).unwrap();
            }
        }
        Change::CellGone(cell) => {
            let _ = std::fs::remove_dir_all(dir.join("cells").join(&ids[*cell]));
        }
        Change::FolderLink(k) => {
            let name = ["failures", "cells", "merged"][*k];
            let p = dir.join(name);
            if p.symlink_metadata().is_ok_and(|m| m.is_dir()) {
                std::fs::remove_dir_all(&p).unwrap();
            } else {
                let _ = std::fs::remove_file(&p);
            }
            std::os::unix::fs::symlink(victim, &p).unwrap();
        }
        Change::Failure(cell, bytes) => {
            let f = dir.join("failures");
            if f.symlink_metadata().is_err() {
                std::fs::create_dir(&f).unwrap();
            }
            if f.symlink_metadata().is_ok_and(|m| m.is_dir()) {
                std::fs::write(f.join(format!("{}.json", ids[*cell])), bytes).unwrap();
            }
        }
    }
}

/// Call `f`; a panic fails the case, an error is fine when it is an input or I/O error.
fn quiet<T>(what: &str, f: impl FnOnce() -> ivf_results::Result<T>) -> Result<(), TestCaseError> {
    match std::panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(_)) => Ok(()),
        Ok(Err(e)) => {
            prop_assert!([1, 2].contains(&e.exit_code()), "{what}: {e}");
            Ok(())
        }
        Err(_) => Err(TestCaseError::fail(format!("{what} panicked"))),
    }
}

fn case_root(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let root = std::env::temp_dir().join(format!("ivf-tamper-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("victim")).unwrap();
    std::fs::write(root.join("victim/results.json"), "theirs").unwrap();
    root
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn a_tampered_sweep_folder_never_writes_outside_itself(
        changes in proptest::collection::vec(change(), 1..4)
    ) {
        let root = case_root("dir");
        let dir = root.join("sweep");
        copy_tree(template(), &dir);
        let victim = root.join("victim");
        for c in &changes {
            apply(&dir, &victim, c);
        }
        let before = snapshot(&root, &dir);
        quiet("status", || Status::of(&dir, 1))?;
        quiet("run", || run::run_shard(&dir, Shard::ALL, 1, &|_, _| {}))?;
        quiet("status", || Status::of(&dir, 3))?;
        quiet("merge", || merge::merge(&dir, &dir.join("merged"), false, false))?;
        quiet("merge --partial", || merge::merge(&dir, &dir.join("merged"), true, false))?;
        quiet("verdicts", || {
            verdict::write(std::slice::from_ref(&dir), &dir.join("v"), 0.05, true, true)
        })?;
        prop_assert_eq!(snapshot(&root, &dir), before, "{:?}", changes);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn random_sweep_files_are_planned_or_refused(
        base in prop_oneof![Just("exp2"), Just("exp1"), Just("nope"), Just("../x.toml"), Just("/etc/passwd")],
        seeds in proptest::collection::vec(0u64..4, 0..3),
        key in prop_oneof![
            Just("beta.k".to_string()),
            Just("safety.tcp_speed_limit".to_string()),
            Just("operator.gentle_force.mean".to_string()),
            Just("robot.file".to_string()),
            Just("backend".to_string()),
            Just("name".to_string()),
            "[a-z]{1,3}(\\.[a-z]{1,3}){0,20}",
        ],
        levels in proptest::collection::vec(
            prop_oneof![
                Just("0.1".to_string()),
                Just("1e308".to_string()),
                Just("-1".to_string()),
                Just("inf".to_string()),
                Just("nan".to_string()),
                Just("\"qp-osqp\"".to_string()),
                Just("\"../../x\"".to_string()),
                Just("[1, 2, 3]".to_string()),
                Just("{ a = 1 }".to_string()),
            ],
            0..4,
        ),
    ) {
        let root = case_root("plan");
        let dir = root.join("sweep");
        let seeds: Vec<String> = seeds.iter().map(u64::to_string).collect();
        let text = format!(
            "base = \"{base}\"\nseeds = [{}]\n[set]\nsubjects = 1\ntrials = 1\ntimeout_s = 0.3\n[factors]\n\"{key}\" = [{}]\n",
            seeds.join(", "),
            levels.join(", ")
        );
        let f = root.join("s.toml");
        std::fs::write(&f, &text).unwrap();
        let before = snapshot(&root, &dir);
        quiet("plan", || {
            let (s, text) = Sweep::load(&f)?;
            let cells = s.cells(false)?;
            Plan::new(&s, &text, "s.toml", cells).write(&dir)
        })?;
        prop_assert_eq!(snapshot(&root, &dir), before, "{}", text);
        let _ = std::fs::remove_dir_all(&root);
    }
}
