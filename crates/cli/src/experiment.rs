//! `ivf experiment`: run the paper's experiments (or any experiment file) in closed loop with
//! simulated operators; one CSV row per trial, optional per-trial trajectories, a summary per
//! scheme beside the paper's figures.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::Backend;
use ivf_figures::figure_data;
use ivf_harness::output::{write_csv, OutputDir, OutputOptions};
use ivf_harness::Error;
use ivf_results::report::{self, TimingRow};
use ivf_sim::Record;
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
    /// IK back-end (see `ivf backends`; default: the experiment file's `backend`, else
    /// qp-goldfarb-idnani).
    #[arg(long, value_parser = crate::input::backend())]
    pub backend: Option<Backend>,
    /// Seed (default: the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Results folder: each experiment writes its own folder `OUT/NAME/` and the figures go to
    /// `OUT/figures/` (each written whole).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Replace earlier outputs of these experiments (and the figures) in `--out`: only the files
    /// their manifests list are deleted.
    #[arg(long)]
    pub force: bool,
    /// Also write one CSV per trial of the per-step state.
    #[arg(long)]
    pub trajectories: bool,
    /// Trials per scheme whose sampled TCP path goes into `OUT/NAME/paths.csv` (the first subjects,
    /// trial 0 each; for the path figure).
    #[arg(long, default_value_t = 3)]
    pub paths: usize,
    /// Do not draw the experiment figures (`ivf report` draws them later from the CSVs).
    #[arg(long)]
    pub no_figures: bool,
}

/// A trajectory as CSV (the csv crate does not flatten arrays with headers).
fn trajectory_csv(path: &Path, r: &TrialResult) -> Result<(), Error> {
    let err = ivf_harness::output::csv_error(path);
    let mut w = csv::Writer::from_path(path).map_err(&err)?;
    w.write_record(report::trajectory_header()).map_err(&err)?;
    for s in &r.trajectory {
        w.write_record(report::trajectory_record(s).iter().map(|x| x.to_string()))
            .map_err(&err)?;
    }
    w.flush().map_err(|e| Error::io("write", path, e))
}

/// The back-end of experiment `e`: the command line's, else the file's, else ours.
fn backend_of(args: &ExperimentArgs, e: &Experiment) -> Backend {
    args.backend
        .or(e.backend)
        .unwrap_or(Backend::QP_GOLDFARB_IDNANI)
}

/// Run `ivf experiment`.
pub fn run(args: &ExperimentArgs) -> Result<String, Error> {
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
            Error::input(format!("experiment {n} with the command-line options: {m}"))
        })?;
        ivf_harness::results::check_name(&e.name)
            .map_err(|m| m.context(format!("experiment {n}")))?;
        crate::input::require_available(backend_of(args, &e))?;
        if args.trajectories
            && e.trajectory_bytes_bound() > ivf_sim::experiment::MAX_TRAJECTORY_BYTES
        {
            return Err(Error::input(format!(
                "--trajectories with experiment {n}: up to {:.1} GiB of trajectories ({} trials of up to {} steps), expected at most {:.0} GiB; record fewer trials or a shorter timeout_s",
                e.trajectory_bytes_bound() / (1u64 << 30) as f64,
                e.trial_count(),
                ivf_kinematics::show(e.steps_per_trial()),
                ivf_sim::experiment::MAX_TRAJECTORY_BYTES / (1u64 << 30) as f64,
            )));
        }
        if exps
            .iter()
            .any(|(x, _, _): &(Experiment, _, _)| x.name == e.name)
        {
            return Err(Error::input(format!(
                "experiment {n}: two experiments are named {:?}; each needs its own folder",
                e.name
            )));
        }
        // Every output folder is claimed before any trial runs: a refusal costs no compute.
        let dir = OutputDir::create(
            &args.out.join(&e.name),
            &OutputOptions::new("experiment", args.force),
        )?;
        exps.push((e, robot, dir));
    }
    let figures_dir = if args.no_figures {
        None
    } else {
        Some(OutputDir::create(
            &args.out.join("figures"),
            &OutputOptions::new("report", args.force),
        )?)
    };
    let total: usize = exps.iter().map(|(e, _, _)| e.trial_count()).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}")
            .expect("valid template"),
    );
    let mut text = String::new();
    let mut done = Vec::new();
    for (e, robot, dir) in exps {
        let record = if args.trajectories {
            Record::Trajectory
        } else {
            Record::Metrics
        };
        let backend = backend_of(args, &e);
        let results = run_experiment(&e, &robot, backend, record, &|| bar.inc(1))?;
        let rows: Vec<TrialMetrics> = results.iter().map(|r| r.metrics.clone()).collect();
        dir.write_with("trials.csv", |p| write_csv(p, &rows))?;
        dir.write_with("timing.csv", |p| {
            write_csv(p, rows.iter().map(TimingRow::from))
        })?;
        let profiles = figure_data::profile_rows(&results);
        dir.write_with("profiles.csv", |p| write_csv(p, &profiles))?;
        let paths = figure_data::path_rows(&results, args.paths);
        dir.write_with("paths.csv", |p| write_csv(p, &paths))?;
        let mut files = vec![
            json!({"file": "trials.csv", "rows": rows.len()}),
            json!({"file": "timing.csv", "rows": rows.len()}),
            json!({"file": "profiles.csv", "rows": profiles.len()}),
            json!({"file": "paths.csv", "rows": paths.len()}),
        ];
        if args.trajectories {
            let traj = dir.create_dir("trajectories")?;
            for r in &results {
                let m = &r.metrics;
                let name = format!("{}_s{:02}_t{:02}.csv", m.scheme, m.subject, m.trial);
                trajectory_csv(&traj.join(&name), r)?;
                files.push(
                    json!({"file": format!("trajectories/{name}"), "rows": r.trajectory.len()}),
                );
            }
        }
        let summary = report::summary(&e, &rows);
        dir.write("summary.txt", &summary)?;
        dir.write(
            ivf_results::summary::SUMMARY_JSON,
            ivf_results::Summary::of(&e, &rows).to_json(),
        )?;
        let warnings = report::held_warnings(&rows);
        let experiment = toml::to_string(&e)
            .map_err(|err| Error::input(format!("cannot describe experiment {}: {err}", e.name)))?;
        dir.finish_with(json!({
            "experiment_name": e.name,
            "seed": e.seed,
            "subjects": e.subjects,
            "trials": e.trials,
            "backend": backend.name(),
            "robot": robot.name,
            "geometry": figure_data::geometry(&e, &robot),
            "files": files,
            "experiment": experiment,
            "warnings": warnings,
            "safety_opt_outs": e.safety.opt_outs(),
        }))?;
        text += &summary;
        for w in &warnings {
            text += &format!("{w}\n");
        }
        text += &format!(
            "rows: {} (compute times: timing.csv, provenance: manifest.json beside it)\n",
            args.out.join(&e.name).join("trials.csv").display(),
        );
        done.push(e.name.clone());
    }
    bar.finish_and_clear();
    if let Some(dir) = figures_dir {
        // The figures of what is in --out now (this run's experiments and any earlier ones).
        let (e1, e2) = match done.as_slice() {
            [a, b] => (a.clone(), b.clone()),
            [a] if a.starts_with("exp1") => (a.clone(), "exp2".into()),
            [a] => ("exp1".into(), a.clone()),
            _ => ("exp1".into(), "exp2".into()),
        };
        let figures = args.out.join("figures");
        let c = ivf_figures::collect(&args.out, &e1, &e2)?;
        ivf_figures::write(&c, &args.out, &figures, ivf_figures::Format::Svg, dir)?;
        let names: Vec<&str> = c.figures.iter().map(|f| f.file).collect();
        text += &format!(
            "figures: {} ({}) and report.html\n",
            figures.display(),
            names.join(", ")
        );
    }
    Ok(text)
}
