//! Experiment statistics and reporting: median and IQR, mean and sd, the summary table per
//! scheme, and the rows of the compute-time and trajectory CSV files.

use crate::experiment::Experiment;
use crate::trial::{TrajectoryRow, TrialMetrics};
use ivf_control::{BackendKind, Scheme};
use serde::Serialize;

/// Median and interquartile range `(median, q1, q3)` of the finite values (linear
/// interpolation between order statistics; NaN when there are none).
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

/// Mean and sample standard deviation of the values an iterator yields (NaN when none), in
/// two passes and without collecting them (the trial loop must not allocate).
pub fn mean_sd<I: Iterator<Item = f64>>(values: impl Fn() -> I) -> (f64, f64) {
    let (n, sum) = values().fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = sum / n as f64;
    let var = if n > 1 {
        values().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Reads one metric of a trial.
pub type Metric = fn(&TrialMetrics) -> f64;

/// The metrics of the summary table, with their labels.
pub const SUMMARY_METRICS: [(&str, Metric); 9] = [
    ("time (s)", |m| m.time_s),
    ("position error (mm)", |m| m.position_error_mm),
    ("orientation error (deg)", |m| m.orientation_error_deg),
    ("path length (m)", |m| m.path_length_m),
    ("energy (J)", |m| m.energy_j),
    ("beta last 10% mean (deg)", |m| m.beta_last10_mean_deg),
    ("beta last 10% sd (deg)", |m| m.beta_last10_sd_deg),
    ("max cone violation (mm)", |m| m.max_cone_violation_mm),
    ("step compute p50 (us)", |m| m.timing.step_time_p50_us),
];

/// The trials of one scheme.
pub fn of_scheme(rows: &[TrialMetrics], scheme: Scheme) -> Vec<&TrialMetrics> {
    rows.iter().filter(|m| m.scheme == scheme).collect()
}

/// Median of one metric over the trials of a scheme.
pub fn scheme_median(rows: &[TrialMetrics], scheme: Scheme, metric: Metric) -> f64 {
    let v: Vec<f64> = of_scheme(rows, scheme).into_iter().map(metric).collect();
    median_iqr(&v).0
}

/// The summary table of one experiment: per scheme, successes and median \[IQR\] of every metric,
/// failures and clipping, the S-VF / I-VF time ratio when both ran, and the paper's figures.
pub fn summary(e: &Experiment, rows: &[TrialMetrics]) -> String {
    let mut s = format!(
        "\n== {} ({}): {} subjects x {} trials, simulated operators\n",
        e.name, e.description, e.subjects, e.trials
    );
    s += &format!("{:<26}", "median [IQR]");
    for sc in &e.schemes {
        s += &format!(" {:>24}", sc.name());
    }
    s += "\n";
    let by: Vec<Vec<&TrialMetrics>> = e.schemes.iter().map(|&sc| of_scheme(rows, sc)).collect();
    s += &format!("{:<26}", "success");
    for b in &by {
        let ok = b.iter().filter(|m| m.success).count();
        s += &format!(" {:>24}", format!("{ok}/{}", b.len()));
    }
    s += "\n";
    for (name, f) in SUMMARY_METRICS {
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
    s += &format!("{:<26}", "failures / clip / tcp-lim");
    for b in &by {
        let (f, c, l): (u64, u64, u64) = b.iter().fold((0, 0, 0), |(f, c, l), m| {
            (
                f + m.solver_failures,
                c + m.joint_clipping_steps,
                l + m.tcp_limited_steps,
            )
        });
        s += &format!(" {:>24}", format!("{f} / {c} / {l}"));
    }
    s += "\n";
    if e.schemes.contains(&Scheme::Ivf) && e.schemes.contains(&Scheme::Svf) {
        let t = |sc| scheme_median(rows, sc, |m| m.time_s);
        s += &format!(
            "time ratio svf / ivf (medians): {:.2}\n",
            t(Scheme::Svf) / t(Scheme::Ivf)
        );
    }
    s += "paper (human subjects, real robot):\n";
    for p in &e.paper {
        s += &format!("  - {p}\n");
    }
    s
}

/// One row of `<experiment>_timing.csv`: compute time of a trial's control steps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingRow {
    /// Scheme.
    pub scheme: Scheme,
    /// Back-end.
    pub backend: BackendKind,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Mean step time (us).
    pub step_time_mean_us: f64,
    /// Median step time (us).
    pub step_time_p50_us: f64,
    /// 99th percentile of the step time (us).
    pub step_time_p99_us: f64,
    /// Largest step time (us).
    pub step_time_max_us: f64,
    /// Control steps.
    pub steps: usize,
}

impl From<&TrialMetrics> for TimingRow {
    fn from(m: &TrialMetrics) -> Self {
        Self {
            scheme: m.scheme,
            backend: m.backend,
            subject: m.subject,
            trial: m.trial,
            step_time_mean_us: m.timing.step_time_mean_us,
            step_time_p50_us: m.timing.step_time_p50_us,
            step_time_p99_us: m.timing.step_time_p99_us,
            step_time_max_us: m.timing.step_time_max_us,
            steps: m.timing.steps,
        }
    }
}

/// Column names of a trajectory CSV (the vectors of [`TrajectoryRow`] flattened: `q0..q6`, ...).
pub fn trajectory_header() -> Vec<String> {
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
    header
}

/// One trajectory row as numbers, in the order of [`trajectory_header`].
pub fn trajectory_record(s: &TrajectoryRow) -> Vec<f64> {
    let mut row = vec![s.t];
    for a in [&s.q[..], &s.p, &s.r, &s.f, &s.tau, &s.v, &s.omega] {
        row.extend_from_slice(a);
    }
    row.extend([s.beta_deg, s.cone_radius, s.dist_axis]);
    row
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::StepTiming;

    fn metrics(scheme: Scheme, time_s: f64) -> TrialMetrics {
        TrialMetrics {
            scheme,
            backend: BackendKind::QpGoldfarbIdnani,
            subject: 0,
            trial: 0,
            success: true,
            timed_out: false,
            time_s,
            position_error_mm: 1.0,
            orientation_error_deg: 1.0,
            path_length_m: 0.5,
            energy_j: 1.0,
            beta_last10_mean_deg: 80.0,
            beta_last10_sd_deg: 5.0,
            beta_initial_deg: 54.0,
            max_cone_violation_mm: 0.0,
            joint_clipping_steps: 0,
            solver_failures: 0,
            tcp_limited_steps: 0,
            timing: StepTiming::default(),
        }
    }

    #[test]
    fn median_and_quartiles_interpolate_and_skip_non_finite_values() {
        assert_eq!(median_iqr(&[4.0, 1.0, 3.0, 2.0]), (2.5, 1.75, 3.25));
        assert_eq!(median_iqr(&[f64::NAN, 7.0, f64::INFINITY]), (7.0, 7.0, 7.0));
        assert!(median_iqr(&[f64::NAN]).0.is_nan());
    }

    #[test]
    fn mean_and_sample_sd() {
        let v = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        let (m, sd) = mean_sd(|| v.iter().copied());
        assert_eq!(m, 5.0);
        assert!((sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_sd(|| [3.0].into_iter()), (3.0, 0.0));
        assert!(mean_sd(std::iter::empty).0.is_nan());
    }

    #[test]
    fn summary_groups_by_scheme_and_reports_the_time_ratio() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let e = Experiment::load("exp1", &robot).unwrap();
        let rows = [
            metrics(Scheme::Ivf, 10.0),
            metrics(Scheme::Ivf, 12.0),
            metrics(Scheme::Svf, 30.0),
            metrics(Scheme::Vf, 99.0), // not in exp1: must not count anywhere
        ];
        let s = summary(&e, &rows);
        assert!(s.contains("time ratio svf / ivf (medians): 2.73"), "{s}");
        let time_line = s.lines().find(|l| l.starts_with("time (s)")).unwrap();
        assert!(time_line.contains("11.000 [10.500, 11.500]"), "{time_line}");
        assert!(time_line.contains("30.000"), "{time_line}");
        assert!(!time_line.contains("99"), "{time_line}");
        let success = s.lines().find(|l| l.starts_with("success")).unwrap();
        assert!(
            success.contains("2/2") && success.contains("1/1"),
            "{success}"
        );
    }

    #[test]
    fn trajectory_rows_match_their_header() {
        let row = TrajectoryRow {
            t: 0.5,
            q: [1.0; 7],
            p: [2.0; 3],
            r: [3.0; 3],
            f: [4.0; 3],
            tau: [5.0; 3],
            v: [6.0; 3],
            omega: [7.0; 3],
            beta_deg: 88.0,
            cone_radius: 0.1,
            dist_axis: 0.2,
        };
        let (h, r) = (trajectory_header(), trajectory_record(&row));
        assert_eq!(h.len(), r.len());
        let at = |name: &str| r[h.iter().position(|x| x == name).unwrap()];
        assert_eq!(
            (at("q6"), at("p0"), at("omega2"), at("beta_deg")),
            (1.0, 2.0, 7.0, 88.0)
        );
        assert_eq!(at("dist_axis"), 0.2);
    }
}
