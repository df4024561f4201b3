//! `ivf experiment`: run the paper's experiments (or any experiment file) in closed loop with
//! simulated operators; one CSV row per trial, optional per-trial trajectories, a summary per
//! scheme beside the paper's figures.

use crate::input::InputError;
use crate::output::write_csv;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::BackendKind;
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_sim::report::{self, TimingRow};
use ivf_sim::{run_experiment, Experiment, TrialMetrics, TrialResult};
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
    let robot = kuka_lbr_med7_r800();
    let backend = args.backend;
    crate::input::require_available(backend)?;
    let names: Vec<&str> = if args.name == "paper" {
        vec!["exp1", "exp2"]
    } else {
        vec![args.name.as_str()]
    };
    let mut exps = Vec::new();
    for n in names {
        let mut e = Experiment::load(n, &robot)?;
        if let Some(s) = args.subjects {
            e.subjects = s;
        }
        if let Some(t) = args.trials {
            e.trials = t;
        }
        if let Some(s) = args.seed {
            e.seed = s;
        }
        if e.subjects == 0 || e.trials == 0 {
            return Err(InputError(format!(
                "--subjects {} --trials {}: expected at least 1 each",
                e.subjects, e.trials
            )));
        }
        exps.push(e);
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError(format!("cannot create {}: {e}", args.out.display())))?;
    let total: usize = exps
        .iter()
        .map(|e| e.schemes.len() * e.subjects * e.trials)
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}")
            .expect("valid template"),
    );
    let mut text = String::new();
    for e in &exps {
        let results = run_experiment(e, &robot, backend, args.trajectories, &|| bar.inc(1))?;
        let rows: Vec<TrialMetrics> = results.iter().map(|r| r.metrics.clone()).collect();
        let csv_path = args.out.join(format!("{}.csv", e.name));
        write_csv(&csv_path, &rows)?;
        let timing_path = args.out.join(format!("{}_timing.csv", e.name));
        write_csv(&timing_path, rows.iter().map(TimingRow::from))?;
        if args.trajectories {
            let dir = args.out.join(format!("{}_trajectories", e.name));
            std::fs::create_dir_all(&dir)
                .map_err(|err| InputError(format!("cannot create {}: {err}", dir.display())))?;
            for r in &results {
                let m = &r.metrics;
                trajectory_csv(
                    &dir.join(format!(
                        "{}_s{:02}_t{:02}.csv",
                        m.scheme, m.subject, m.trial
                    )),
                    r,
                )?;
            }
        }
        text += &report::summary(e, &rows);
        text += &format!(
            "rows: {} (compute times: {})\n",
            csv_path.display(),
            timing_path.display()
        );
    }
    bar.finish_and_clear();
    Ok(text)
}
