//! `ivf sweep` end to end: a small grid planned, run by shards in any order and thread count,
//! killed mid-run and finished, merged byte-identically; bad input refused with nothing lost.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ivf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(args)
        .output()
        .expect("ivf runs")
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

fn refused(args: &[&str], code: i32, fragment: &str) {
    let o = ivf(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "ivf {args:?}: {err}");
    assert!(err.contains(fragment), "ivf {args:?}: {err}");
}

/// A scratch folder with a small sweep file: 2 factors x 2 levels x 2 seeds on exp2, one
/// subject, one trial, short trials (seconds in a debug build).
fn scratch(name: &str) -> (PathBuf, String) {
    scratch_with(name, 2.0)
}

/// [`scratch`] with trials of up to `timeout_s`.
fn scratch_with(name: &str, timeout_s: f64) -> (PathBuf, String) {
    let (d, file) = folder_with(
        name,
        "small.toml",
        &format!(
            r#"base = "exp2"
seeds = [1, 2]
[set]
subjects = 1
trials = 1
timeout_s = {timeout_s:?}
[factors]
"operator.contact_patience_s.mean" = [1.0, 5.0]
beta.k = [0.0, 0.2]
"#
        ),
    );
    (d, file.display().to_string())
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// An empty scratch folder of this test process, and a sweep file `file` in it with `text`.
fn folder_with(name: &str, file: &str, text: &str) -> (PathBuf, PathBuf) {
    let d = std::env::temp_dir().join(format!("ivf-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join(file);
    std::fs::write(&f, text).unwrap();
    (d, f)
}

#[test]
fn shards_in_any_order_and_thread_count_merge_to_the_same_bytes() {
    let (d, file) = scratch("shards");
    let (a, b) = (d.join("a"), d.join("b"));
    assert!(ok(&["sweep", "plan", &file, "--out", &s(&a)]).contains("planned 8 cells"));
    // The same plan again changes nothing; another plan is refused.
    assert!(ok(&["sweep", "plan", &file, "--out", &s(&a)]).contains("holds this plan already"));
    let other = d.join("other.toml");
    std::fs::write(&other, "base = \"exp2\"\nseeds = [3]\n").unwrap();
    refused(
        &["sweep", "plan", &s(&other), "--out", &s(&a)],
        2,
        "holds another sweep's plan",
    );
    // Shards 2, 0, 1 of 3, with different thread counts; a shard run twice skips its cells.
    ok(&["sweep", "run", &s(&a), "--shard", "2/3", "--threads", "2"]);
    let st = ok(&["sweep", "status", &s(&a), "--shards", "3", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&st).unwrap();
    assert_eq!(
        (
            v["cells"].as_u64(),
            v["done"].as_u64(),
            v["missing"].as_u64()
        ),
        (Some(8), Some(2), Some(6))
    );
    assert_eq!(v["shards"][2]["done"], 2);
    assert_eq!(v["shards"][0]["done"], 0);
    refused(&["sweep", "merge", &s(&a)], 2, "6 of 8 cells are missing");
    ok(&["sweep", "run", &s(&a), "--shard", "0/3", "--threads", "1"]);
    ok(&["sweep", "run", &s(&a), "--shard", "1/3"]);
    assert!(
        ok(&["sweep", "run", &s(&a), "--shard", "1/3"]).contains("3 complete before, 0 run now")
    );
    ok(&["sweep", "merge", &s(&a)]);
    // The whole plan in one shard, elsewhere.
    ok(&["sweep", "plan", &file, "--out", &s(&b)]);
    ok(&["sweep", "run", &s(&b), "--threads", "1"]);
    ok(&["sweep", "merge", &s(&b), "--out", &s(&d.join("b-merged"))]);
    let ma = std::fs::read(a.join("merged/sweep.csv")).unwrap();
    let mb = std::fs::read(d.join("b-merged/sweep.csv")).unwrap();
    assert!(ma == mb, "merges differ");
    let text = String::from_utf8(ma).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("cell,experiment_seed,operator.contact_patience_s.mean,beta.k,scheme,"),
        "{header}"
    );
    // 8 cells x 5 schemes x 1 subject x 1 trial, in plan order (factors first slowest, seeds
    // innermost).
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 40);
    let lead: Vec<(&str, &str, &str)> =
        rows.iter().step_by(5).map(|r| (r[1], r[2], r[3])).collect();
    assert_eq!(lead[0], ("1", "1.0", "0.0"));
    assert_eq!(lead[1], ("2", "1.0", "0.0"));
    assert_eq!(lead[2], ("1", "1.0", "0.2"));
    assert_eq!(lead[7], ("2", "5.0", "0.2"));
    // summary.csv against its own computation from sweep.csv: the path length of VF at beta.k = 0.2,
    // and VF - I-VF paired by cell and subject.
    let col = |name: &str| header.split(',').position(|h| h == name).unwrap();
    let (k, sc, t, cell, sub) = (
        col("beta.k"),
        col("scheme"),
        col("path_length_m"),
        col("cell"),
        col("subject"),
    );
    let at = |scheme: &str| -> Vec<&Vec<&str>> {
        rows.iter()
            .filter(|r| r[k] == "0.2" && r[sc] == scheme)
            .collect()
    };
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        }
    };
    // A row's I-VF partner: the same cell and subject.
    let partner = |r: &Vec<&str>| {
        at("ivf")
            .into_iter()
            .find(|x| x[cell] == r[cell] && x[sub] == r[sub])
            .unwrap()
            .clone()
    };
    let vf_times: Vec<f64> = at("vf").iter().map(|r| r[t].parse().unwrap()).collect();
    let diffs: Vec<f64> = at("vf")
        .iter()
        .map(|r| r[t].parse::<f64>().unwrap() - partner(r)[t].parse::<f64>().unwrap())
        .collect();
    let summary = std::fs::read_to_string(a.join("merged/summary.csv")).unwrap();
    let line = summary
        .lines()
        .find(|l| l.starts_with("beta.k,0.2,vf,path_length_m,"))
        .unwrap_or_else(|| panic!("no row for beta.k 0.2, vf, path_length_m:\n{summary}"));
    let f: Vec<&str> = line.split(',').collect();
    assert_eq!(f[4], "4", "{line}");
    let mean = vf_times.iter().sum::<f64>() / 4.0;
    assert!(
        (f[5].parse::<f64>().unwrap() - mean).abs() < 1e-12,
        "{line}"
    );
    assert!(
        (f[6].parse::<f64>().unwrap() - median(vf_times)).abs() < 1e-12,
        "{line}"
    );
    assert_eq!(f[9], "4", "{line}");
    assert!(
        (f[10].parse::<f64>().unwrap() - median(diffs.clone())).abs() < 1e-12,
        "{line}"
    );
    let above = diffs.iter().filter(|d| **d > 0.0).count() as f64 / 4.0;
    assert_eq!(f[13].parse::<f64>().unwrap(), above, "{line}");
    // A time-out censors a time, but its pair stays in (as a bound or a tie): every pair counts.
    let out = col("timed_out");
    for scheme in ["vf", "adm"] {
        let pairs = at(scheme);
        let kept = pairs.len();
        assert!(pairs.iter().all(|r| !partner(r)[out].is_empty()));
        let prefix = format!("beta.k,0.2,{scheme},time_s,");
        let line = summary.lines().find(|l| l.starts_with(&prefix)).unwrap();
        assert_eq!(line.split(',').nth(9).unwrap(), kept.to_string(), "{line}");
    }
    // I-VF has no paired difference with itself.
    assert!(summary
        .lines()
        .any(|l| l.starts_with("beta.k,0.2,ivf,path_length_m,4,") && l.ends_with(",,,,,")));
    // A second merge replaces the first whole.
    ok(&["sweep", "merge", &s(&a)]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_killed_run_leaves_no_cell_that_looks_complete_and_the_rerun_finishes() {
    // Cells of about 0.1-0.3 s, so that the kills land while cells run and while they are
    // written.
    let (d, file) = scratch_with("kill", 30.0);
    let a = d.join("a");
    ok(&["sweep", "plan", &file, "--out", &s(&a)]);
    let mut cut_short = 0;
    for delay_ms in [100u64, 250, 400, 550] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ivf"))
            .args(["sweep", "run", &s(&a), "--threads", "2"])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&ok(&["sweep", "status", &s(&a), "--json"])).unwrap();
        assert_eq!(v["broken"].as_array().unwrap().len(), 0, "{v}");
        // Every cell counted done is complete (the merge checks each file's SHA-256).
        if v["done"] == v["cells"] {
            break;
        }
        cut_short += 1;
        ok(&[
            "sweep",
            "merge",
            &s(&a),
            "--partial",
            "--out",
            &s(&d.join("partial")),
        ]);
    }
    assert!(cut_short > 0, "no kill landed before the sweep was done");
    ok(&["sweep", "run", &s(&a)]);
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["sweep", "status", &s(&a), "--json"])).unwrap();
    assert_eq!(v["done"], 8);
    ok(&["sweep", "merge", &s(&a)]);
    // The same bytes as a run that was never killed.
    let b = d.join("b");
    ok(&["sweep", "plan", &file, "--out", &s(&b)]);
    ok(&["sweep", "run", &s(&b)]);
    ok(&["sweep", "merge", &s(&b)]);
    assert!(
        std::fs::read(a.join("merged/sweep.csv")).unwrap()
            == std::fs::read(b.join("merged/sweep.csv")).unwrap(),
        "a killed and resumed sweep merges differently"
    );
    // No staging folders or lock files left beside the cells.
    let leftovers: Vec<String> = std::fs::read_dir(a.join("cells"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_input_is_refused_and_a_broken_cell_is_never_overwritten() {
    let (d, file) = scratch("bad");
    let a = d.join("a");
    refused(&["sweep", "run", &s(&a)], 2, "no plan.json");
    ok(&["sweep", "plan", &file, "--out", &s(&a)]);
    for (shard, why) in [
        ("3/3", "I must be below N"),
        ("0/0", "N out of range"),
        ("x", "no '/'"),
    ] {
        refused(
            &["sweep", "run", &s(&a), "--shard", shard],
            2,
            &format!("--shard {shard}"),
        );
        let _ = why;
    }
    refused(
        &["sweep", "status", &s(&a), "--shards", "0"],
        2,
        "--shards 0",
    );
    refused(
        &["sweep", "slurm", &s(&a), "--tasks", "9"],
        2,
        "the plan has 8 cells",
    );
    refused(
        &[
            "sweep",
            "slurm",
            &s(&a),
            "--tasks",
            "2",
            "--partition",
            "a b",
        ],
        2,
        "--partition",
    );
    ok(&["sweep", "run", &s(&a), "--shard", "0/4", "--threads", "1"]);
    // Damage a complete cell: it is reported, left as it is, and blocks the merge.
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("plan.json")).unwrap()).unwrap();
    let id = plan["cells"][0]["id"].as_str().unwrap().to_string();
    let rows = a.join("cells").join(&id).join("trials.csv");
    std::fs::write(&rows, "edited by hand\n").unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["sweep", "status", &s(&a), "--json"])).unwrap();
    assert!(v["broken"][0].as_str().unwrap().contains(&id), "{v}");
    refused(
        &["sweep", "run", &s(&a), "--shard", "0/4"],
        2,
        "do not match their manifests",
    );
    refused(&["sweep", "merge", &s(&a)], 2, &id);
    // With --partial the broken cell is left out, and said so.
    let merged = ok(&["sweep", "merge", &s(&a), "--partial"]);
    assert!(
        merged.contains("left out 1 cells that do not match their manifests")
            && merged.contains(&id),
        "{merged}"
    );
    assert_eq!(std::fs::read_to_string(&rows).unwrap(), "edited by hand\n");
    // The job script names this binary and the folder, one task per shard.
    let out = ok(&[
        "sweep",
        "slurm",
        &s(&a),
        "--tasks",
        "4",
        "--max-parallel",
        "2",
        "--time",
        "0:10:00",
    ]);
    assert!(out.contains("sweep.sbatch"));
    let script = std::fs::read_to_string(a.join("sweep.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-3%2") && script.contains("#SBATCH --time=0:10:00"),
        "{script}"
    );
    assert!(
        script.contains("sweep run") && script.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\""),
        "{script}"
    );
    // With --missing, only the shards with missing cells (shard 0 holds the broken cell).
    ok(&["sweep", "slurm", &s(&a), "--tasks", "4", "--missing"]);
    let script = std::fs::read_to_string(a.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0,1,2,3\n"), "{script}");
    // A job script we did not write is not replaced.
    std::fs::write(a.join("sweep.sbatch"), "#!/bin/bash\n# mine\n").unwrap();
    refused(
        &["sweep", "slurm", &s(&a), "--tasks", "2"],
        2,
        "not written by `ivf sweep slurm`",
    );
    // sbatch missing from PATH.
    std::fs::remove_file(a.join("sweep.sbatch")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(["sweep", "slurm", &s(&a), "--tasks", "2", "--submit"])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sbatch is not on PATH"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_cell_is_the_experiment_it_resolves_to() {
    let (d, file) = folder_with(
        "same",
        "one.toml",
        "base = \"exp2\"\nseeds = [7]\n[set]\nsubjects = 2\ntrials = 1\n",
    );
    let a = d.join("a");
    ok(&["sweep", "plan", &s(&file), "--out", &s(&a)]);
    ok(&["sweep", "run", &s(&a)]);
    let e = d.join("e.toml");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("plan.json")).unwrap()).unwrap();
    let cell = &plan["cells"][0];
    let id = cell["id"].as_str().unwrap();
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(a.join("cells").join(id).join("manifest.json")).unwrap(),
    )
    .unwrap();
    std::fs::write(&e, manifest["experiment"].as_str().unwrap()).unwrap();
    let out = d.join("results");
    ok(&["experiment", &s(&e), "--out", &s(&out), "--no-figures"]);
    let direct = std::fs::read(out.join("exp2/trials.csv")).unwrap();
    let swept = std::fs::read(a.join("cells").join(id).join("trials.csv")).unwrap();
    assert!(
        direct == swept,
        "the cell's rows differ from `ivf experiment` of its experiment"
    );
    // And that experiment is exp2 with the overrides and the seed: the same rows as
    // `ivf experiment exp2` given them on the command line.
    let r2 = d.join("r2");
    ok(&[
        "experiment",
        "exp2",
        "--subjects",
        "2",
        "--trials",
        "1",
        "--seed",
        "7",
        "--out",
        &s(&r2),
        "--no-figures",
    ]);
    assert!(std::fs::read(r2.join("exp2/trials.csv")).unwrap() == swept);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn timing_cells_refuse_to_mix_cpu_models_and_ask_for_exclusive_nodes() {
    let problems = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../problems/ivf_near_target"
    );
    let (d, file) = folder_with(
        "timing",
        "timing.toml",
        &format!(
            "seeds = [0]\n[bench]\nproblems = [{problems:?}]\nrepeat = 2\ncold_only = true\n[factors]\nsolvers = [\"goldfarb-idnani\", \"clarabel\"]\n"
        ),
    );
    let a = d.join("a");
    ok(&["sweep", "plan", &s(&file), "--out", &s(&a)]);
    ok(&["sweep", "run", &s(&a)]);
    ok(&["sweep", "merge", &s(&a)]);
    let merged = std::fs::read_to_string(a.join("merged/sweep.csv")).unwrap();
    let header = merged.lines().next().unwrap();
    assert!(
        header.starts_with("cell,experiment_seed,solvers,cpu,problem,solver,settings,runtime,"),
        "{header}"
    );
    let n = std::fs::read_dir(problems)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter(|p| p.file_stem().is_some_and(|s| s != "manifest"))
        .count();
    assert_eq!(merged.lines().count(), 1 + 2 * n);
    assert!(!a.join("merged/summary.csv").exists());
    // One cell "measured" on another CPU: the merge refuses, --mix-hosts accepts.
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("plan.json")).unwrap()).unwrap();
    let id = plan["cells"][1]["id"].as_str().unwrap();
    let mpath = a.join("cells").join(id).join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mpath).unwrap()).unwrap();
    m["cpu"] = "Another CPU".into();
    std::fs::write(&mpath, m.to_string()).unwrap();
    refused(&["sweep", "merge", &s(&a)], 2, "2 CPU models");
    ok(&["sweep", "merge", &s(&a), "--mix-hosts"]);
    ok(&["sweep", "slurm", &s(&a), "--tasks", "2"]);
    let script = std::fs::read_to_string(a.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --exclusive\n"), "{script}");
    // Bad timing configurations name the key.
    std::fs::write(&file, "seeds = [0]\n[bench]\nproblems = [\"nowhere\"]\n").unwrap();
    refused(
        &["sweep", "plan", &s(&file), "--out", &s(&d.join("b"))],
        2,
        "bench.problems",
    );
    std::fs::write(
        &file,
        format!(
            "seeds = [0]\n[bench]\nproblems = [{problems:?}]\n[factors]\nsolvers = [\"cplex\"]\n"
        ),
    )
    .unwrap();
    refused(
        &["sweep", "plan", &s(&file), "--out", &s(&d.join("b"))],
        2,
        "bench.solvers",
    );
    std::fs::write(
        &file,
        "base = \"exp2\"\nseeds = [0]\n[bench]\nproblems = []\n",
    )
    .unwrap();
    refused(
        &["sweep", "plan", &s(&file), "--out", &s(&d.join("b"))],
        2,
        "not both or neither",
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_backend_is_a_factor_like_any_other() {
    let (d, file) = folder_with("backend", "b.toml", "base = \"exp2\"\nseeds = [1]\n[set]\nsubjects = 1\ntrials = 1\ntimeout_s = 2.0\n[factors]\nbackend = [\"qp-goldfarb-idnani\", \"classical\"]\n");
    let a = d.join("a");
    ok(&["sweep", "plan", &s(&file), "--out", &s(&a)]);
    ok(&["sweep", "run", &s(&a)]);
    ok(&["sweep", "merge", &s(&a)]);
    let merged = std::fs::read_to_string(a.join("merged/sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = merged
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // The factor column and the rows' own backend column agree (2 cells x 5 schemes).
    assert_eq!(rows.len(), 10);
    for r in &rows {
        assert_eq!(r[2], r[4], "{r:?}");
    }
    assert_eq!(rows[0][2], "qp-goldfarb-idnani");
    assert_eq!(rows[5][2], "classical");
    std::fs::write(
        &file,
        "base = \"exp2\"\nseeds = [1]\n[factors]\nbackend = [\"qp-cplex\"]\n",
    )
    .unwrap();
    refused(
        &["sweep", "plan", &s(&file), "--out", &s(&d.join("b"))],
        2,
        "qp-cplex",
    );
    // An experiment file may name its back-end; the command line overrides it.
    let e = d.join("e.toml");
    let exp2 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../experiments/exp2.toml"
    ))
    .unwrap();
    std::fs::write(&e, format!("backend = \"classical\"\n{exp2}")).unwrap();
    let out = d.join("r");
    let backends = |extra: &[&str]| -> Vec<String> {
        let (file, o) = (s(&e), s(&out));
        let mut args = vec!["experiment", &file, "--out", &o, "--subjects", "1"];
        args.extend(["--trials", "1", "--no-figures", "--force"]);
        args.extend_from_slice(extra);
        ok(&args);
        let t = std::fs::read_to_string(out.join("exp2/trials.csv")).unwrap();
        t.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().to_string())
            .collect()
    };
    assert!(backends(&[]).iter().all(|b| b == "classical"));
    assert!(backends(&["--backend", "qp-goldfarb-idnani"])
        .iter()
        .all(|b| b == "qp-goldfarb-idnani"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn verdicts_judge_every_claim_on_every_cell_of_one_build() {
    let (d, f) = folder_with(
        "verdicts",
        "claims.toml",
        r#"base = "exp1"
seeds = [1, 2]
[set]
subjects = 3
trials = 1
timeout_s = 30.0
[factors]
"operator.mode_switch_s.mean" = [0.0, 1.5]
"#,
    );
    let (a, out) = (d.join("a"), d.join("v"));
    ok(&["sweep", "plan", &s(&f), "--out", &s(&a)]);
    ok(&["sweep", "run", &s(&a), "--shard", "0/2"]);
    refused(
        &["sweep", "verdicts", &s(&a), "--out", &s(&out)],
        2,
        "2 of 4 cells are missing",
    );
    ok(&["sweep", "run", &s(&a), "--shard", "1/2"]);
    let text = ok(&["sweep", "verdicts", &s(&a), "--out", &s(&out)]);
    assert!(
        text.contains("**exp1**: 4 distinct cells at 2 levels (seeds 1, 2;"),
        "{text}"
    );
    assert!(
        text.contains(
            "| S-VF takes longer than I-VF | `time_s` | svf - ivf > 0 | **underpowered** |"
        ),
        "{text}"
    );
    // One row per claim (exp1 has nine) and cell, each traced to its cell and commit.
    let csv = std::fs::read_to_string(out.join("verdicts.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let h = r.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 36, "{csv}");
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    for row in &rows {
        // Three subjects a cell: too few for any verdict.
        assert_eq!(&row[col("verdict")], "underpowered", "{row:?}");
        assert_eq!(&row[col("subjects")], "3", "{row:?}");
        assert!(row[col("level")].starts_with("operator.mode_switch_s.mean = "));
    }
    // One row per claim and level, the level's two seeds pooled (still too few subjects).
    let levels = std::fs::read_to_string(out.join("levels.csv")).unwrap();
    let mut r = csv::Reader::from_reader(levels.as_bytes());
    let h = r.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 18, "{levels}");
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    for row in &rows {
        assert_eq!(
            (
                &row[col("cells")],
                &row[col("seeds")],
                &row[col("subjects")]
            ),
            ("2", "1 2", "6"),
            "{row:?}"
        );
        assert_eq!(&row[col("verdict")], "underpowered", "{row:?}");
    }
    let md = std::fs::read_to_string(out.join("verdicts.md")).unwrap();
    assert!(
        md.contains("## Per level and seed") && md.contains("| seed 1 | seed 2 |"),
        "{md}"
    );
    // Written whole, replaced only when asked.
    refused(
        &["sweep", "verdicts", &s(&a), "--out", &s(&out)],
        2,
        "pass --force",
    );
    ok(&["sweep", "verdicts", &s(&a), "--out", &s(&out), "--force"]);
    refused(
        &[
            "sweep",
            "verdicts",
            &s(&a),
            "--out",
            &s(&d.join("w")),
            "--alpha",
            "1.5",
        ],
        2,
        "--alpha 1.5",
    );
    // Cells run by another build do not mix with these.
    let cell = std::fs::read_dir(a.join("cells"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let m = cell.join("manifest.json");
    let text = std::fs::read_to_string(&m).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["commit"] = "0123456789abcdef".into();
    std::fs::write(&m, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    refused(
        &["sweep", "verdicts", &s(&a), "--out", &s(&d.join("w"))],
        2,
        "run by 2 builds of ivf",
    );
    // A base without claims has nothing to judge.
    let (e, g) = folder_with(
        "verdicts-none",
        "none.toml",
        "base = \"exp1\"\nseeds = [1]\n[set]\nsubjects = 1\ntrials = 1\ntimeout_s = 1.0\nclaims = []\n",
    );
    ok(&["sweep", "plan", &s(&g), "--out", &s(&e.join("a"))]);
    refused(
        &[
            "sweep",
            "verdicts",
            &s(&e.join("a")),
            "--out",
            &s(&e.join("v")),
        ],
        2,
        "has no [[claims]]",
    );
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&e);
}
