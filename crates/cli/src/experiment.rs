//! `ivf experiment`: run the paper's experiments (or any experiment file) in closed loop with
//! simulated operators; one CSV row per trial, optional per-trial trajectories, a summary per
//! scheme beside the paper's figures.

use crate::input::InputError;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_ik::BackendKind;
use ivf_kinematics::kuka_lbr_med7_r800;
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
    #[arg(long, default_value = "qp-dense")]
    pub backend: String,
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

/// Median and interquartile range (linear interpolation) of the finite values.
pub fn median_iqr(values: &[f64]) -> (f64, f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x.fract());
        if i + 1 < v.len() {
            v[i] * (1.0 - f) + v[i + 1] * f
        } else {
            v[i]
        }
    };
    (q(0.5), q(0.25), q(0.75))
}

fn write_csv<T: serde::Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = T>,
) -> Result<(), InputError> {
    let mut w = csv::Writer::from_path(path)
        .map_err(|e| InputError(format!("cannot write {}: {e}", path.display())))?;
    for r in rows {
        w.serialize(r)
            .map_err(|e| InputError(format!("cannot write {}: {e}", path.display())))?;
    }
    w.flush()
        .map_err(|e| InputError(format!("cannot write {}: {e}", path.display())))
}

/// Flatten a trajectory row for CSV (the csv crate does not flatten arrays with headers).
fn trajectory_csv(path: &Path, r: &TrialResult) -> Result<(), InputError> {
    let mut w = csv::Writer::from_path(path)
        .map_err(|e| InputError(format!("cannot write {}: {e}", path.display())))?;
    let mut header = vec!["t".to_string()];
    for (name, n) in [
        ("q", 7),
        ("p", 3),
        ("r", 3),
        ("f", 3),
        ("tau", 3),
        ("v", 3),
        ("omega", 3),
    ] {
        header.extend((0..n).map(|i| format!("{name}{i}")));
    }
    header.extend(["beta_deg", "cone_radius", "dist_axis"].map(String::from));
    w.write_record(&header)
        .map_err(|e| InputError(e.to_string()))?;
    for s in &r.trajectory {
        let mut row = vec![s.t];
        for a in [&s.q[..], &s.p, &s.r, &s.f, &s.tau, &s.v, &s.omega] {
            row.extend_from_slice(a);
        }
        row.extend([s.beta_deg, s.cone_radius, s.dist_axis]);
        w.write_record(row.iter().map(|x| x.to_string()))
            .map_err(|e| InputError(e.to_string()))?;
    }
    w.flush().map_err(|e| InputError(e.to_string()))
}

/// Reads one metric of a trial.
type Metric = fn(&TrialMetrics) -> f64;

/// The summary table of one experiment.
pub fn summary(e: &Experiment, rows: &[TrialMetrics]) -> String {
    let metrics: [(&str, Metric); 9] = [
        ("time (s)", |m| m.time_s),
        ("position error (mm)", |m| m.position_error_mm),
        ("orientation error (deg)", |m| m.orientation_error_deg),
        ("path length (m)", |m| m.path_length_m),
        ("energy (J)", |m| m.energy_j),
        ("beta last 10% mean (deg)", |m| m.beta_last10_mean_deg),
        ("beta last 10% sd (deg)", |m| m.beta_last10_sd_deg),
        ("max cone violation (mm)", |m| m.max_cone_violation_mm),
        ("step compute mean (us)", |m| m.timing.step_time_mean_us),
    ];
    let mut s = format!(
        "\n== {} ({}): {} subjects x {} trials, simulated operators\n",
        e.name, e.description, e.subjects, e.trials
    );
    s += &format!("{:<26}", "median [IQR]");
    for sc in &e.schemes {
        s += &format!(" {:>24}", sc.name());
    }
    s += "\n";
    let by: Vec<Vec<&TrialMetrics>> = e
        .schemes
        .iter()
        .map(|sc| rows.iter().filter(|m| m.scheme == sc.name()).collect())
        .collect();
    s += &format!("{:<26}", "success");
    for b in &by {
        let ok = b.iter().filter(|m| m.success).count();
        s += &format!(" {:>24}", format!("{ok}/{}", b.len()));
    }
    s += "\n";
    for (name, f) in metrics {
        s += &format!("{name:<26}");
        for b in &by {
            let v: Vec<f64> = b.iter().map(|m| f(m)).collect();
            let (med, lo, hi) = median_iqr(&v);
            s += &format!(
                " {:>24}",
                if med.is_nan() {
                    "-".to_string()
                } else {
                    format!("{med:.3} [{lo:.3}, {hi:.3}]")
                }
            );
        }
        s += "\n";
    }
    s += &format!("{:<26}", "solver failures / clipping");
    for b in &by {
        let (f, c): (u64, u64) = b.iter().fold((0, 0), |(f, c), m| {
            (f + m.solver_failures, c + m.joint_clipping_steps)
        });
        s += &format!(" {:>24}", format!("{f} / {c}"));
    }
    s += "\n";
    if let (Some(i), Some(sv)) = (
        e.schemes.iter().position(|x| x.name() == "ivf"),
        e.schemes.iter().position(|x| x.name() == "svf"),
    ) {
        let t = |k: usize| median_iqr(&by[k].iter().map(|m| m.time_s).collect::<Vec<_>>()).0;
        s += &format!("time ratio svf / ivf (medians): {:.2}\n", t(sv) / t(i));
    }
    s += "paper (human subjects, real robot):\n";
    for p in &e.paper {
        s += &format!("  - {p}\n");
    }
    s
}

/// Run `ivf experiment`.
pub fn run(args: &ExperimentArgs) -> Result<String, InputError> {
    let robot = kuka_lbr_med7_r800();
    let backend = BackendKind::from_name(&args.backend).ok_or_else(|| {
        let names: Vec<&str> = BackendKind::ALL.iter().map(|b| b.0).collect();
        InputError(format!(
            "--backend {:?}: expected one of {}",
            args.backend,
            names.join(", ")
        ))
    })?;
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
    let mut report = String::new();
    for e in &exps {
        let results = run_experiment(e, &robot, backend, args.trajectories, &|| bar.inc(1))?;
        let rows: Vec<TrialMetrics> = results.iter().map(|r| r.metrics.clone()).collect();
        let csv_path = args.out.join(format!("{}.csv", e.name));
        write_csv(&csv_path, &rows)?;
        #[derive(serde::Serialize)]
        struct TimingRow<'a> {
            scheme: &'a str,
            backend: &'a str,
            subject: usize,
            trial: usize,
            step_time_mean_us: f64,
            step_time_max_us: f64,
            steps: usize,
        }
        let timing_path = args.out.join(format!("{}_timing.csv", e.name));
        write_csv(
            &timing_path,
            rows.iter().map(|m| TimingRow {
                scheme: &m.scheme,
                backend: &m.backend,
                subject: m.subject,
                trial: m.trial,
                step_time_mean_us: m.timing.step_time_mean_us,
                step_time_max_us: m.timing.step_time_max_us,
                steps: m.timing.steps,
            }),
        )?;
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
        report += &summary(e, &rows);
        report += &format!(
            "rows: {} (compute times: {})\n",
            csv_path.display(),
            timing_path.display()
        );
    }
    bar.finish_and_clear();
    Ok(report)
}
