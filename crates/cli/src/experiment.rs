//! `ivf experiment`: run the paper's experiments (or any experiment file) in closed loop with
//! simulated operators; one CSV row per trial, optional per-trial trajectories, a summary per
//! scheme beside the paper's figures.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::Backend;
use ivf_harness::experiment::{self, Request};
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::Error;
use std::path::PathBuf;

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

/// Run `ivf experiment`.
pub fn run(args: &ExperimentArgs) -> Result<String, Error> {
    let request = Request {
        name: args.name.clone(),
        subjects: args.subjects,
        trials: args.trials,
        seed: args.seed,
        backend: args.backend,
        out: args.out.clone(),
        force: args.force,
        trajectories: args.trajectories,
        paths: args.paths,
    };
    let prepared = experiment::prepare(&request)?;
    // The figures' folder too is claimed before any trial runs.
    let figures_dir = if args.no_figures {
        None
    } else {
        Some(OutputDir::create(
            &args.out.join("figures"),
            &OutputOptions::new("report", args.force),
        )?)
    };
    let bar = ProgressBar::new(prepared.trials() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}")
            .expect("valid template"),
    );
    let outcome = experiment::run(prepared, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let mut text = outcome.text;
    if let Some(dir) = figures_dir {
        text += &ivf_figures::after_experiments(&args.out, &outcome.names, dir)?;
    }
    Ok(text)
}
