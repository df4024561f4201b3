//! The control-loop latency harness: a deterministic workload replayed
//! through [`Controller::step`], every step timed on its own with the controller's clock
//! ([`StepClock`](ivf_control::StepClock): the time-stamp counter, calibrated against the
//! monotonic clock) into an HdrHistogram, and the distribution summarised per back-end and
//! option. The clock's own cost (one reading pair of that clock, measured and reported as
//! `clock_overhead_ns`) is inside every sample and is not subtracted.

use hdrhistogram::Histogram;
use ivf_control::{Backend, ControlError, ControlSettings, Controller, Scheme, SvfMode, Workspace};
use ivf_guidance::{GuidanceParams, Target};
use ivf_kinematics::{Robot7, Q7};
use ivf_sim::runner::subjects;
use ivf_sim::{run_trial, Experiment};
use nalgebra::Vector3;
use rand::SeedableRng;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One fixture and the states replayed under it, in order.
#[derive(Clone, Debug)]
pub struct Run {
    /// Fixture start `p_i`.
    pub start: Vector3<f64>,
    /// Target pose.
    pub target: Target,
    /// `(q, force, torque)` per step.
    pub states: Vec<(Q7, Vector3<f64>, Vector3<f64>)>,
}

/// A deterministic sequence of control inputs.
#[derive(Clone, Debug)]
pub struct Workload {
    /// Name for tables (`closed-loop`, `random`, or the file).
    pub name: String,
    /// The runs, replayed one after the other (and from the start again when steps remain).
    pub runs: Vec<Run>,
}

impl Workload {
    /// The states of a recorded closed-loop trial: `exp2`, I-VF, its first subject, the
    /// experiment's seed, the Goldfarb-Idnani back-end (what a user guiding the arm produces).
    pub fn closed_loop(robot: &Robot7) -> Result<Self, ivf_results::Error> {
        let e = Experiment::load("exp2", robot)?;
        let setup = e.trial_setup(
            robot,
            Scheme::Ivf,
            Backend::QP_GOLDFARB_IDNANI,
            ivf_sim::Record::Trajectory,
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(e.seed);
        let r = run_trial(robot, &setup, subjects(&e)[0], (0, 0), &mut rng)?;
        let states = r
            .trajectory
            .iter()
            .map(|s| (Q7::from(s.q), Vector3::from(s.f), Vector3::from(s.tau)))
            .collect();
        Ok(Self {
            name: "closed-loop".into(),
            runs: vec![Run {
                start: ivf_control::start_pose(robot, &e.q0()).translation,
                target: setup.target,
                states,
            }],
        })
    }

    /// A workload of the given runs (e.g. random states, one run each, or exported problems).
    pub fn from_runs(name: &str, runs: impl IntoIterator<Item = Run>) -> Self {
        Self {
            name: name.into(),
            runs: runs.into_iter().collect(),
        }
    }

    /// Steps in one pass.
    pub fn len(&self) -> usize {
        self.runs.iter().map(|r| r.states.len()).sum()
    }

    /// Whether it has no step.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct LatencyConfig {
    /// Timed steps.
    pub steps: u64,
    /// Untimed steps first (caches, branch predictors, warm starts).
    pub warmup: u64,
    /// The control period's budget (us): steps over it are counted.
    pub budget_us: f64,
}

/// The summary of one back-end x option (one row of `latency.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LatencyRow {
    /// Back-end.
    pub backend: String,
    /// Gradient of beta.
    pub gradient: String,
    /// Hessian in the QP cost.
    pub hessian: String,
    /// Workload name.
    pub workload: String,
    /// Timed steps.
    pub steps: u64,
    /// Mean (us).
    pub mean_us: f64,
    /// Standard deviation (us).
    pub sd_us: f64,
    /// Median (us).
    pub p50_us: f64,
    /// 90th percentile (us).
    pub p90_us: f64,
    /// 99th percentile (us).
    pub p99_us: f64,
    /// 99.9th percentile (us).
    pub p999_us: f64,
    /// 99.99th percentile (us).
    pub p9999_us: f64,
    /// Largest (us).
    pub max_us: f64,
    /// The budget (us).
    pub budget_us: f64,
    /// Steps over the budget.
    pub over_budget: u64,
    /// Steps over 10 us.
    pub over_10us: u64,
    /// Timed steps whose solver did not report solved (the step's fallback ran).
    pub failed_steps: u64,
    /// Steps the controller refused (an input out of its contract): not timed, not in `steps`.
    pub refused_steps: u64,
    /// Untimed warm-up steps before them.
    pub warmup: u64,
    /// Cost of one clock read pair (ns), inside every sample, not subtracted.
    pub clock_overhead_ns: f64,
    /// Whether (and where) the measuring thread was pinned; set by the caller.
    pub pinned: String,
    /// Commit of the binary; set by the caller.
    pub commit: String,
    /// Machine; set by the caller.
    pub machine: String,
}

pub use ivf_results::stats::new_histogram;

/// What one latency row measures: a back-end with its control settings.
#[derive(Clone, Debug)]
pub struct Variant {
    /// The back-end.
    pub backend: Backend,
    /// Its settings (gradient and Hessian methods among them).
    pub settings: ControlSettings,
}

/// Replay `workload` through a controller per run with the `variant`'s back-end and settings,
/// and time `cfg.steps` steps after `cfg.warmup`. `hist` receives every timed step (ns);
/// `progress` is called every 10000 steps with the count so far. A run that is replayed again
/// starts from a reset workspace (outside the timing).
pub fn measure(
    robot: &Robot7,
    params: &GuidanceParams,
    workload: &Workload,
    variant: &Variant,
    cfg: &LatencyConfig,
    hist: &mut Histogram<u64>,
    progress: &dyn Fn(u64),
) -> Result<LatencyRow, ControlError> {
    let (backend, settings) = (variant.backend, &variant.settings);
    let mut loops: Vec<(Controller, Workspace, &Run)> = Vec::with_capacity(workload.runs.len());
    for run in &workload.runs {
        let c = Controller::for_fixture(
            robot,
            params.clone(),
            &run.start,
            run.target,
            Scheme::Ivf,
            backend,
            settings.clone(),
        )?;
        let ws = c.workspace();
        loops.push((c, ws, run));
    }
    hist.reset();
    let (mut run_k, mut state_k, mut failed, mut refused) = (0usize, 0usize, 0u64, 0u64);
    let total = cfg.warmup + cfg.steps;
    for n in 0..total {
        let (c, ws, run) = &mut loops[run_k];
        let (q, f, tau) = &run.states[state_k];
        let t0 = c.clock().now();
        let out = c.step(ws, q, f, tau, SvfMode::Translate);
        let ns = c.clock().nanos_since(t0);
        if n >= cfg.warmup {
            match out {
                Ok(o) => {
                    hist.saturating_record(ns.max(1));
                    failed += !o.diagnostics.status.is_solved() as u64;
                }
                Err(_) => refused += 1,
            }
            if (n - cfg.warmup + 1).is_multiple_of(10_000) {
                progress(n - cfg.warmup + 1);
            }
        }
        state_k += 1;
        if state_k == run.states.len() {
            if run.states.len() > 1 {
                ws.reset();
            }
            state_k = 0;
            run_k = (run_k + 1) % loops.len();
        }
    }
    let us = |ns: u64| ns as f64 * 1e-3;
    let q = |p: f64| us(hist.value_at_quantile(p));
    Ok(LatencyRow {
        backend: backend.name().to_string(),
        gradient: settings.beta.gradient.name().to_string(),
        hessian: settings.ik.hessian.name().to_string(),
        workload: workload.name.clone(),
        steps: hist.len(),
        mean_us: hist.mean() * 1e-3,
        sd_us: hist.stdev() * 1e-3,
        p50_us: q(0.5),
        p90_us: q(0.9),
        p99_us: q(0.99),
        p999_us: q(0.999),
        p9999_us: q(0.9999),
        max_us: us(hist.max()),
        budget_us: cfg.budget_us,
        over_budget: hist.count_between((cfg.budget_us * 1e3) as u64 + 1, u64::MAX),
        over_10us: hist.count_between(10_001, u64::MAX),
        failed_steps: failed,
        refused_steps: refused,
        warmup: cfg.warmup,
        // The clock that timed the samples (every controller's shares one calibration).
        clock_overhead_ns: loops[0].0.clock().pair_cost_ns(),
        pinned: String::new(),
        commit: String::new(),
        machine: String::new(),
    })
}

/// The histogram as HdrHistogram's percentile-distribution text (`.hgrm`, values in us), as
/// `HistogramLogProcessor` writes it and the HdrHistogram plotter reads it.
pub fn percentile_distribution(hist: &Histogram<u64>) -> String {
    let mut s = format!(
        "{:>12} {:>14} {:>10} {:>14}\n\n",
        "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
    );
    let mut total = 0u64;
    for v in hist.iter_quantiles(5) {
        total += v.count_since_last_iteration();
        let p = v.quantile_iterated_to();
        let value = hist.highest_equivalent(v.value_iterated_to()) as f64 * 1e-3;
        if p < 1.0 {
            s += &format!(
                "{value:12.3} {p:2.12} {total:10} {:14.2}\n",
                1.0 / (1.0 - p)
            );
        } else {
            s += &format!("{value:12.3} {p:2.12} {total:10}\n");
        }
    }
    s += &format!(
        "#[Mean    = {:12.3}, StdDeviation   = {:12.3}]\n",
        hist.mean() * 1e-3,
        hist.stdev() * 1e-3
    );
    s += &format!(
        "#[Max     = {:12.3}, Total count    = {:12}]\n",
        hist.max() as f64 * 1e-3,
        hist.len()
    );
    s += &format!(
        "#[Buckets = {:12}, SubBuckets     = {:12}]\n",
        hist.buckets(),
        hist.distinct_values()
    );
    s
}

impl Workload {
    /// The workload named on the command line: `closed-loop`, `random` (1000 random states of
    /// every kind), or an exported problem folder or file (its states: `metadata` of
    /// `ivf-qp/1`).
    pub fn parse(spec: &str) -> ivf_results::Result<Self> {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        match spec {
            "closed-loop" => Workload::closed_loop(&robot),
            "random" => {
                let states =
                    crate::states::random_states(1, 1000, &robot, &GuidanceParams::default());
                Ok(Workload::from_runs(
                    "random",
                    states.into_iter().map(|s| Run {
                        start: s.start,
                        target: s.target,
                        states: vec![(s.q, s.force, s.torque)],
                    }),
                ))
            }
            path => problem_workload(Path::new(path)),
        }
    }
}

/// The states of exported problems: a folder of `ivf-qp/1` JSON files, or one file.
fn problem_workload(path: &Path) -> ivf_results::Result<Workload> {
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| ivf_results::Error::input(format!("--workload {}: {e}", path.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        v.sort();
        v
    } else if path.is_file() {
        vec![path.to_path_buf()]
    } else {
        return Err(ivf_results::Error::input(format!(
            "--workload {:?}: expected closed-loop, random, or an exported problem folder or file",
            path.display().to_string()
        )));
    };
    let mut runs = Vec::with_capacity(files.len());
    for f in &files {
        let text = ivf_kinematics::input_file::read_text(f)
            .map_err(|e| ivf_results::Error::input(format!("--workload {e}")))?;
        let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            ivf_results::Error::input(format!("--workload {}: not JSON: {e}", f.display()))
        })?;
        // A folder holds problems beside other JSON (the exporter's manifest): read problems only.
        if doc.get("schema").and_then(|s| s.as_str()) != Some("ivf-qp/1") {
            if path.is_dir() {
                continue;
            }
            return Err(ivf_results::Error::input(format!(
                "--workload {}: not an exported problem (no \"schema\": \"ivf-qp/1\")",
                f.display()
            )));
        }
        let m = &doc["metadata"];
        let vec = |field: &str, v: &serde_json::Value| -> ivf_results::Result<Vec<f64>> {
            v.as_array()
                .and_then(|a| a.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>())
                .ok_or_else(|| {
                    ivf_results::Error::input(format!(
                        "--workload {}: metadata.{field} is missing or not a list of numbers",
                        f.display()
                    ))
                })
        };
        let q = vec("q", &m["q"])?;
        let v3 = |field: &str, v: &serde_json::Value| -> ivf_results::Result<Vector3<f64>> {
            let x = vec(field, v)?;
            (x.len() == 3)
                .then(|| Vector3::new(x[0], x[1], x[2]))
                .ok_or_else(|| {
                    ivf_results::Error::input(format!(
                        "--workload {}: metadata.{field} has {} numbers, expected 3",
                        f.display(),
                        x.len()
                    ))
                })
        };
        if q.len() != 7 {
            return Err(ivf_results::Error::input(format!(
                "--workload {}: metadata.q has {} numbers, expected 7",
                f.display(),
                q.len()
            )));
        }
        runs.push(Run {
            start: v3("start", &m["start"])?,
            target: Target::from_rotation_vector(
                v3("target.position", &m["target"]["position"])?,
                v3("target.rotation_vector", &m["target"]["rotation_vector"])?,
            ),
            states: vec![(
                Q7::from_column_slice(&q),
                v3("force", &m["force"])?,
                v3("torque", &m["torque"])?,
            )],
        });
    }
    if runs.is_empty() {
        return Err(ivf_results::Error::input(format!(
            "--workload {}: no problem files (.json of schema ivf-qp/1)",
            path.display()
        )));
    }
    Ok(Workload::from_runs(&path.display().to_string(), runs))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> (Robot7, Workload) {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let mut w = Workload::closed_loop(&robot).unwrap();
        w.runs[0].states.truncate(300);
        (robot, w)
    }

    #[test]
    fn the_closed_loop_workload_is_a_recorded_trial() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let w = Workload::closed_loop(&robot).unwrap();
        assert_eq!(w.runs.len(), 1);
        assert!(w.len() > 1000, "{}", w.len());
        // Deterministic: the same states again.
        let again = Workload::closed_loop(&robot).unwrap();
        assert_eq!(w.runs[0].states, again.runs[0].states);
        // The operator pushes during the trial.
        assert!(w.runs[0].states.iter().any(|(_, f, _)| f.norm() > 1.0));
    }

    #[test]
    fn every_timed_step_is_counted_and_the_percentiles_are_ordered() {
        let (robot, w) = tiny();
        let cfg = LatencyConfig {
            steps: 1000,
            warmup: 100,
            budget_us: 0.001, // every step is over a 1 ns budget
        };
        let mut h = new_histogram();
        let calls = std::cell::Cell::new(0);
        let row = measure(
            &robot,
            &GuidanceParams::default(),
            &w,
            &Variant {
                backend: Backend::QP_GOLDFARB_IDNANI,
                settings: ControlSettings::default(),
            },
            &cfg,
            &mut h,
            &|_| calls.set(calls.get() + 1),
        )
        .unwrap();
        assert_eq!(row.steps, 1000);
        assert_eq!(row.over_budget, 1000);
        assert_eq!(row.failed_steps, 0);
        assert!(row.p50_us <= row.p90_us && row.p90_us <= row.p99_us && row.p99_us <= row.max_us);
        assert!(row.p50_us > 0.0 && row.mean_us > 0.0);
        assert_eq!(
            (row.backend.as_str(), row.hessian.as_str()),
            ("qp-goldfarb-idnani", "off")
        );
        assert_eq!(calls.get(), 0, "progress every 10000 steps only");
    }

    #[test]
    fn the_hgrm_text_ends_at_the_total_count() {
        let mut h = new_histogram();
        for ns in [1000u64, 1500, 2000, 2500, 40_000] {
            h.record(ns).unwrap();
        }
        let text = percentile_distribution(&h);
        let rows: Vec<Vec<&str>> = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .skip(1)
            .map(|l| l.split_whitespace().collect())
            .collect();
        let last = rows.last().unwrap();
        assert_eq!(last[2], "5", "{text}");
        assert!(
            (last[0].parse::<f64>().unwrap() - 40.0).abs() < 0.05,
            "{text}"
        );
        assert!(text.contains("Total count    =            5"), "{text}");
        // Values and counts never decrease.
        for w in rows.windows(2) {
            assert!(w[0][0].parse::<f64>().unwrap() <= w[1][0].parse::<f64>().unwrap());
            assert!(w[0][2].parse::<u64>().unwrap() <= w[1][2].parse::<u64>().unwrap());
        }
    }
}
