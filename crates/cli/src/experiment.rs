//! `ivf experiment`: run the paper's experiments (or any experiment file) in closed loop with
//! simulated operators; one CSV row per trial, optional per-trial trajectories, a summary per
//! scheme beside the paper's figures.

use crate::input::InputError;
use crate::output::{write_csv, OutputDir};
use crate::report::figure_data;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::BackendKind;
use ivf_sim::report::{self, TimingRow};
use ivf_sim::{run_experiment, Experiment, TrialMetrics, TrialResult};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `ivf experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// `exp1`, `exp2`, `paper` (both) or an experiment file (TOML).
    pub name: String,
    /// Subjects (default: the experiment's).
    #[arg(long)]
    pub subjects: Option<usize>,
    /// Trials per subject and scheme (default: the experiment's).
    #[arg(long)]
    pub trials: Option<usize>,
    /// IK back-end (see `ivf backends`).
    #[arg(long, value_enum, default_value_t = BackendKind::QpGoldfarbIdnani)]
    pub backend: BackendKind,
    /// Seed (default: the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Also write one CSV per trial of the per-step state.
    #[arg(long)]
    pub trajectories: bool,
    /// Trials per scheme whose sampled TCP path goes into `NAME_paths.csv` (the first subjects,
    /// trial 0 each; for the path figure).
    #[arg(long, default_value_t = 3)]
    pub paths: usize,
    /// Do not draw the experiment figures (`ivf report` draws them later from the CSVs).
    #[arg(long)]
    pub no_figures: bool,
}

/// A trajectory as CSV (the csv crate does not flatten arrays with headers).
fn trajectory_csv(path: &Path, r: &TrialResult) -> Result<(), InputError> {
    let err = |e: csv::Error| InputError(format!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(report::trajectory_header()).map_err(err)?;
    for s in &r.trajectory {
        w.write_record(report::trajectory_record(s).iter().map(|x| x.to_string()))
            .map_err(err)?;
    }
    w.flush()
        .map_err(|e| InputError(format!("cannot write {}: {e}", path.display())))
}

/// Run `ivf experiment`.
pub fn run(args: &ExperimentArgs) -> Result<String, InputError> {
    let backend = args.backend;
    crate::input::require_available(backend)?;
    let names: Vec<&str> = if args.name == "paper" {
        vec!["exp1", "exp2"]
    } else {
        vec![args.name.as_str()]
    };
    let mut exps = Vec::new();
    for n in names {
        let (mut e, robot) = Experiment::load_with_robot(n)?;
        if let Some(s) = args.subjects {
            e.subjects = s;
        }
        if let Some(t) = args.trials {
            e.trials = t;
        }
        if let Some(s) = args.seed {
            e.seed = s;
        }
        // The overrides obey the file's bounds; the error names the field they set.
        e.validate(&robot).map_err(|m| {
            InputError(format!("experiment {n} with the command-line options: {m}"))
        })?;
        exps.push((e, robot));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError(format!("cannot create {}: {e}", args.out.display())))?;
    let total: usize = exps
        .iter()
        .map(|(e, _)| e.schemes.len() * e.subjects * e.trials)
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}")
            .expect("valid template"),
    );
    let mut text = String::new();
    for (e, robot) in &exps {
        let results = run_experiment(e, robot, backend, args.trajectories, &|| bar.inc(1))?;
        let rows: Vec<TrialMetrics> = results.iter().map(|r| r.metrics.clone()).collect();
        // Everything of this run is written into a staging folder first, then moved into
        // `--out` (replacing this experiment's previous files, trajectories included): every file
        // is whole, and the manifest, moved last, says which run the files are from.
        let stage = OutputDir::create(&args.out.join(format!(".{}.staging", e.name)), true)?;
        let csv_name = format!("{}.csv", e.name);
        let timing_name = format!("{}_timing.csv", e.name);
        let traj_name = format!("{}_trajectories", e.name);
        let profiles_name = format!("{}_profiles.csv", e.name);
        let paths_name = format!("{}_paths.csv", e.name);
        stage.write_with(&csv_name, |p| write_csv(p, &rows))?;
        stage.write_with(&timing_name, |p| {
            write_csv(p, rows.iter().map(TimingRow::from))
        })?;
        let profiles = figure_data::profile_rows(&results);
        stage.write_with(&profiles_name, |p| write_csv(p, &profiles))?;
        let paths = figure_data::path_rows(&results, args.paths);
        stage.write_with(&paths_name, |p| write_csv(p, &paths))?;
        let mut files = vec![
            json!({"file": csv_name, "rows": rows.len()}),
            json!({"file": timing_name, "rows": rows.len()}),
            json!({"file": profiles_name, "rows": profiles.len()}),
            json!({"file": paths_name, "rows": paths.len()}),
        ];
        if args.trajectories {
            let dir = stage.path(&traj_name);
            std::fs::create_dir_all(&dir)
                .map_err(|err| InputError(format!("cannot create {}: {err}", dir.display())))?;
            for r in &results {
                let m = &r.metrics;
                let name = format!("{}_s{:02}_t{:02}.csv", m.scheme, m.subject, m.trial);
                trajectory_csv(&dir.join(&name), r)?;
                files.push(
                    json!({"file": format!("{traj_name}/{name}"), "rows": r.trajectory.len()}),
                );
            }
        }
        let experiment = toml::to_string(e)
            .map_err(|err| InputError(format!("cannot describe experiment {}: {err}", e.name)))?;
        stage.finish_with(json!({
            "experiment_name": e.name,
            "seed": e.seed,
            "subjects": e.subjects,
            "trials": e.trials,
            "backend": backend.name(),
            "robot": robot.name,
            "geometry": figure_data::geometry(e, robot),
            "files": files,
            "experiment": experiment,
        }))?;
        let staged = args.out.join(format!(".{}.staging", e.name));
        let manifest = format!("{}_manifest.json", e.name);
        let names = [
            &csv_name,
            &timing_name,
            &profiles_name,
            &paths_name,
            &traj_name,
            &manifest,
        ];
        for name in names {
            let old = args.out.join(name);
            if old.is_dir() {
                std::fs::remove_dir_all(&old)
            } else if old.exists() {
                std::fs::remove_file(&old)
            } else {
                Ok(())
            }
            .map_err(|err| InputError(format!("cannot replace {}: {err}", old.display())))?;
        }
        for to in names {
            let from = if to == &manifest { "manifest.json" } else { to };
            let src = staged.join(from);
            if src.exists() {
                std::fs::rename(&src, args.out.join(to)).map_err(|err| {
                    InputError(format!("cannot move {} into place: {err}", src.display()))
                })?;
            }
        }
        let _ = std::fs::remove_dir(&staged);
        let summary = report::summary(e, &rows);
        // The summary beside the rows, for the report page (written whole: temporary + rename).
        let summary_path = args.out.join(format!("{}_summary.txt", e.name));
        let tmp = args.out.join(format!(".{}_summary.txt.partial", e.name));
        std::fs::write(&tmp, &summary)
            .and_then(|()| std::fs::rename(&tmp, &summary_path))
            .map_err(|err| InputError(format!("cannot write {}: {err}", summary_path.display())))?;
        text += &summary;
        text += &format!(
            "rows: {} (compute times: {}; provenance: {})\n",
            args.out.join(&csv_name).display(),
            args.out.join(&timing_name).display(),
            args.out.join(&manifest).display()
        );
    }
    bar.finish_and_clear();
    if !args.no_figures {
        // The figures of what is in --out now (this run's experiments and any earlier ones).
        let (e1, e2) = match exps.as_slice() {
            [(a, _), (b, _)] => (a.name.clone(), b.name.clone()),
            [(a, _)] if a.name.starts_with("exp1") => (a.name.clone(), "exp2".into()),
            [(a, _)] => ("exp1".into(), a.name.clone()),
            _ => ("exp1".into(), "exp2".into()),
        };
        let figures = args.out.join("figures");
        let c = crate::report::collect(&args.out, &e1, &e2)?;
        crate::report::write(&c, &args.out, &figures, crate::report::Format::Svg, false)?;
        let names: Vec<&str> = c.figures.iter().map(|f| f.file).collect();
        text += &format!(
            "figures: {} ({}) and report.html\n",
            figures.display(),
            names.join(", ")
        );
    }
    Ok(text)
}
