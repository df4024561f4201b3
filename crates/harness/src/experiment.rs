//! The experiment instrument (`ivf experiment`): experiments loaded with the command line's
//! overrides and checked, every output folder claimed before any trial runs, then each run in
//! closed loop and its folder written whole: `trials.csv`, `timing.csv`, `profiles.csv`,
//! `paths.csv`, optional trajectories, `summary.txt`, `summary.json` and the manifest.

use ivf_control::Backend;
use ivf_kinematics::Robot7;
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::run::{ExperimentRun, RunFacts, Standalone, Written};
use ivf_results::TrialRow;
use ivf_results::{Error, Result};
use ivf_sim::rows::{geometry, path_rows, profile_rows};
use ivf_sim::{run_experiment, Experiment, Record};
use std::path::PathBuf;

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct Request {
    /// `exp1`, `exp2`, `paper` (both) or an experiment file.
    pub name: String,
    /// Subjects instead of the experiment's.
    pub subjects: Option<usize>,
    /// Trials per subject and scheme instead of the experiment's.
    pub trials: Option<usize>,
    /// Seed instead of the experiment's.
    pub seed: Option<u64>,
    /// Back-end instead of the experiment file's (else qp-goldfarb-idnani).
    pub backend: Option<Backend>,
    /// The results folder: each experiment writes `OUT/NAME/`.
    pub out: PathBuf,
    /// Replace earlier outputs of ours.
    pub force: bool,
    /// Also write one CSV per trial of the per-step state.
    pub trajectories: bool,
    /// Trials per scheme whose sampled TCP path goes into `paths.csv`.
    pub paths: usize,
}

/// Experiments checked and their folders claimed: nothing has run yet.
pub struct Prepared {
    runs: Vec<(Experiment, Robot7, Backend, OutputDir)>,
    request: Request,
}

/// What a run wrote.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The experiments' names, in order (each wrote `OUT/NAME/`).
    pub names: Vec<String>,
    /// The summaries and where the rows are, as printed.
    pub text: String,
}

impl Prepared {
    /// Trials of all the experiments.
    pub fn trials(&self) -> usize {
        self.runs.iter().map(|(e, ..)| e.trial_count()).sum()
    }
}

/// The back-end of experiment `e`: the request's, else the file's, else ours.
fn backend_of(request: &Request, e: &Experiment) -> Backend {
    request
        .backend
        .or(e.backend)
        .unwrap_or(Backend::QP_GOLDFARB_IDNANI)
}

/// Load and check the experiments of `request` and claim their output folders.
pub fn prepare(request: &Request) -> Result<Prepared> {
    let names: Vec<&str> = if request.name == "paper" {
        vec!["exp1", "exp2"]
    } else {
        vec![request.name.as_str()]
    };
    let mut runs: Vec<(Experiment, Robot7, Backend, OutputDir)> = Vec::new();
    for n in names {
        let (mut e, robot) = Experiment::load_with_robot(n)?;
        if let Some(s) = request.subjects {
            e.subjects = s;
        }
        if let Some(t) = request.trials {
            e.trials = t;
        }
        if let Some(s) = request.seed {
            e.seed = s;
        }
        // The overrides obey the file's bounds; the error names the field they set.
        e.validate(&robot).map_err(|m| {
            Error::input(format!("experiment {n} with the command-line options: {m}"))
        })?;
        ivf_results::layout::check_name(&e.name)
            .map_err(|m| m.context(format!("experiment {n}")))?;
        let backend = backend_of(request, &e);
        ivf_results::error::require_backend(backend)?;
        if request.trajectories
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
        if runs.iter().any(|(x, ..)| x.name == e.name) {
            return Err(Error::input(format!(
                "experiment {n}: two experiments are named {:?}; each needs its own folder",
                e.name
            )));
        }
        // Every output folder is claimed before any trial runs: a refusal costs no compute.
        let dir = OutputDir::create(
            &request.out.join(&e.name),
            &OutputOptions::new("experiment", request.force),
        )?;
        runs.push((e, robot, backend, dir));
    }
    Ok(Prepared {
        runs,
        request: request.clone(),
    })
}

/// Run the prepared experiments and write each folder whole; `progress` is called once per
/// finished trial.
pub fn run(prepared: Prepared, progress: &(dyn Fn() + Sync)) -> Result<Outcome> {
    let request = prepared.request;
    let (mut text, mut names) = (String::new(), Vec::new());
    for (e, robot, backend, dir) in prepared.runs {
        let record = if request.trajectories {
            Record::Trajectory
        } else {
            Record::Metrics
        };
        let results = run_experiment(&e, &robot, backend, record, progress)?;
        let rows: Vec<TrialRow> = results.iter().map(|r| r.metrics.clone()).collect();
        let profiles = profile_rows(&results);
        let paths = path_rows(&results, request.paths);
        let trajectories = if request.trajectories {
            results
                .iter()
                .map(|r| {
                    let m = &r.metrics;
                    let name = format!("{}_s{:02}_t{:02}.csv", m.scheme, m.subject, m.trial);
                    (name, r.trajectory.as_slice())
                })
                .collect()
        } else {
            Vec::new()
        };
        let run = ExperimentRun {
            design: e.design(),
            rows: &rows,
            profiles: &profiles,
            paths: &paths,
            trajectories,
        };
        let facts = RunFacts {
            backend: backend.name().into(),
            robot: robot.name.clone(),
            geometry: geometry(&e, &robot),
            experiment: toml::to_string(&e).map_err(|err| {
                Error::input(format!("cannot describe experiment {}: {err}", e.name))
            })?,
            safety_opt_outs: e.safety.opt_outs().iter().map(|s| s.to_string()).collect(),
        };
        let Written { summary, warnings } = run.write(dir, facts, Standalone {})?;
        text += &summary;
        for w in &warnings {
            text += &format!("{w}\n");
        }
        text += &format!(
            "rows: {} (compute times: timing.csv, provenance: manifest.json beside it)\n",
            request.out.join(&e.name).join("trials.csv").display(),
        );
        names.push(e.name.clone());
    }
    Ok(Outcome { names, text })
}
