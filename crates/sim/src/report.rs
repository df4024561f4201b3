//! Experiment statistics and reporting: median and IQR, mean and sd, the summary table per
//! scheme, and the rows of the compute-time and trajectory CSV files.

use crate::experiment::Experiment;
use crate::trial::{TrajectoryRow, TrialMetrics};
use ivf_control::{Backend, Scheme};
use serde::{Deserialize, Serialize};

pub use crate::stats::{mean_sd, median_iqr};

/// Reads one metric of a trial.
pub type Metric = fn(&TrialMetrics) -> f64;

/// The metrics of the summary table, with their labels.
pub const SUMMARY_METRICS: [(&str, Metric); 12] = [
    ("time (s)", |m| m.time_s),
    ("position error (mm)", |m| m.position_error_mm),
    ("orientation error (deg)", |m| m.orientation_error_deg),
    ("path length (m)", |m| m.path_length_m),
    ("energy (J)", |m| m.energy_j),
    ("effort |f| dt (N s)", |m| m.effort_force_ns),
    ("orient. err. arrival (deg)", |m| {
        m.orientation_error_on_arrival_deg
    }),
    ("beta approach mean (deg)", |m| m.beta_approach_mean_deg),
    ("beta approach |90-b| (deg)", |m| {
        m.beta_approach_abs_dev_deg
    }),
    ("max cone violation (mm)", |m| m.max_cone_violation_mm),
    ("contact phase (s)", |m| m.settle_s),
    ("step compute p50 (us)", |m| m.timing.step_time_p50_us),
];

/// The metrics the paired table compares, by their labels in [`SUMMARY_METRICS`].
pub const PAIRED_METRICS: [&str; 5] = [
    "time (s)",
    "position error (mm)",
    "orientation error (deg)",
    "orient. err. arrival (deg)",
    "effort |f| dt (N s)",
];

/// A metric of [`SUMMARY_METRICS`] by its label.
pub fn summary_metric(label: &str) -> Option<(&'static str, Metric)> {
    SUMMARY_METRICS.iter().copied().find(|(l, _)| *l == label)
}

/// The trials of one scheme.
pub fn of_scheme(rows: &[TrialMetrics], scheme: Scheme) -> Vec<&TrialMetrics> {
    rows.iter().filter(|m| m.scheme == scheme).collect()
}

/// Median of one metric over the trials of a scheme.
pub fn scheme_median(rows: &[TrialMetrics], scheme: Scheme, metric: Metric) -> f64 {
    let v: Vec<f64> = of_scheme(rows, scheme).into_iter().map(metric).collect();
    median_iqr(&v).0
}

/// A paired comparison of scheme `b` against scheme `a` on one metric, over the trials both ran
/// with the same (subject, trial), hence the same operator and noise.
#[derive(Clone, Debug, PartialEq)]
pub struct Paired {
    /// Pairs.
    pub n: usize,
    /// Median of `b - a`.
    pub median_diff: f64,
    /// Bootstrap 95 % confidence interval of that median (2000 resamples, fixed seed).
    pub ci: (f64, f64),
    /// Two-sided Wilcoxon signed-rank p (normal approximation, mid-ranks for ties, zero
    /// differences dropped, no continuity correction: scipy's `zero_method="wilcox",
    /// correction=False, method="approx"`).
    pub wilcoxon_p: f64,
    /// Fraction of pairs in which `a` is lower (better for times and errors).
    pub a_lower: f64,
}

/// Pair the trials of `a` and `b` by (subject, trial) and compare `metric`.
pub fn paired(rows: &[TrialMetrics], a: Scheme, b: Scheme, metric: Metric) -> Option<Paired> {
    let mut d = Vec::new();
    for ra in rows.iter().filter(|m| m.scheme == a) {
        if let Some(rb) = rows
            .iter()
            .find(|m| m.scheme == b && (m.subject, m.trial) == (ra.subject, ra.trial))
        {
            let (x, y) = (metric(ra), metric(rb));
            if x.is_finite() && y.is_finite() {
                d.push(y - x);
            }
        }
    }
    if d.is_empty() {
        return None;
    }
    let median = |v: &[f64]| median_iqr(v).0;
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        rng = rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut boot: Vec<f64> = (0..2000)
        .map(|_| {
            let sample: Vec<f64> = (0..d.len())
                .map(|_| d[(next() % d.len() as u64) as usize])
                .collect();
            median(&sample)
        })
        .collect();
    boot.sort_by(|x, y| x.total_cmp(y));
    Some(Paired {
        n: d.len(),
        median_diff: median(&d),
        ci: (boot[49], boot[1949]),
        wilcoxon_p: wilcoxon_p(&d),
        a_lower: d.iter().filter(|x| **x > 0.0).count() as f64 / d.len() as f64,
    })
}

/// Two-sided Wilcoxon signed-rank p-value of differences `d` (see [`Paired::wilcoxon_p`]).
pub fn wilcoxon_p(d: &[f64]) -> f64 {
    let mut v: Vec<f64> = d.iter().copied().filter(|x| *x != 0.0).collect();
    let n = v.len();
    if n == 0 {
        return 1.0;
    }
    v.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Mid-ranks over ties of |d|, and the tie correction of the variance.
    let (mut w_plus, mut ties) = (0.0, 0.0);
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && v[j + 1].abs() == v[i].abs() {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        for x in &v[i..=j] {
            if *x > 0.0 {
                w_plus += rank;
            }
        }
        i = j + 1;
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties / 48.0;
    if var <= 0.0 {
        return 1.0;
    }
    let z = (w_plus - mean).abs() / var.sqrt();
    erfc(z / std::f64::consts::SQRT_2)
}

/// Complementary error function (Numerical Recipes' erfcc, relative error below 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// The paired comparisons the summary prints: I-VF against every other scheme of the experiment.
pub fn paired_table(e: &Experiment, rows: &[TrialMetrics]) -> String {
    let mut s = String::new();
    if !e.schemes.contains(&Scheme::Ivf) {
        return s;
    }
    for &other in e.schemes.iter().filter(|&&x| x != Scheme::Ivf) {
        s += &format!("paired {other} - ivf (same subject, trial and noise):\n");
        for (name, f) in PAIRED_METRICS.iter().filter_map(|l| summary_metric(l)) {
            if let Some(p) = paired(rows, Scheme::Ivf, other, f) {
                s += &format!(
                    "  {name:<24} median {:+.3} [95% CI {:+.3}, {:+.3}], Wilcoxon p {}, ivf lower in {:.0}% of {} pairs\n",
                    p.median_diff,
                    p.ci.0,
                    p.ci.1,
                    if p.wilcoxon_p < 1e-3 {
                        format!("{:.1e}", p.wilcoxon_p)
                    } else {
                        format!("{:.3}", p.wilcoxon_p)
                    },
                    p.a_lower * 100.0,
                    p.n
                );
            }
        }
    }
    s
}

/// The beta range the cone allows (deg): the null-space motion moves the TCP only inside the
/// cone, so `eta_g` stays within phi of the cone axis and beta within `beta0 +- phi` (for a
/// target rotation axis that stays put; rotating the tool about another axis moves it).
pub fn reachable_beta(e: &Experiment) -> (f64, f64) {
    let (b0, phi) = (e.target.beta0_deg, e.guidance.cone_half_angle_deg);
    ((b0 - phi).max(0.0), (b0 + phi).min(180.0))
}

/// The summary table of one experiment: the reachable beta range, per scheme successes and
/// median \[IQR\] of every metric, failures and clipping, the paired differences and the
/// paper's figures.
pub fn summary(e: &Experiment, rows: &[TrialMetrics]) -> String {
    let mut s = format!(
        "\n== {} ({}): {} subjects x {} trials, simulated operators\n",
        e.name, e.description, e.subjects, e.trials
    );
    let (lo, hi) = reachable_beta(e);
    s += &format!(
        "cone phi = {} deg, beta0 = {} deg, beta rule {}, mu rule {}: inside the cone beta stays in [{lo:.0}, {hi:.0}] deg{}\n",
        e.guidance.cone_half_angle_deg,
        e.target.beta0_deg,
        e.beta.rule,
        e.beta.mu_rule,
        if (lo..=hi).contains(&90.0) { "" } else { " (90 deg is not reachable)" }
    );
    let op = &e.operator;
    let r = op.grip_offset.map(|x| x.mean * 1e3);
    s += &format!(
        "operator: grip {} (r_grip mean ({:.0}, {:.0}, {:.0}) mm in the TCP frame, compensation {}), push {}, S-VF rotation mode {}\n",
        op.grip,
        r[0],
        r[1],
        r[2],
        op.grip_compensation.mean,
        op.push,
        e.guidance.svf_rotate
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
    s += &format!("{:<26}", "infeasible steps");
    for b in &by {
        s += &format!(" {:>24}", b.iter().map(|m| m.infeasible_steps).sum::<u64>());
    }
    s += "\n";
    s += &format!("{:<26}", "contact time-outs / switch");
    for b in &by {
        let t = b.iter().filter(|m| m.settle_timed_out).count();
        let w: u32 = b.iter().map(|m| m.mode_switches).sum();
        s += &format!(" {:>24}", format!("{t} / {w}"));
    }
    s += "\n";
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
    s += &paired_table(e, rows);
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
    pub backend: Backend,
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

/// One bin of one trial's beta profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileRow {
    /// Scheme name.
    pub scheme: String,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Lower edge of the progress bin.
    pub progress_lo: f64,
    /// Upper edge of the progress bin.
    pub progress_hi: f64,
    /// Mean beta of the steps in the bin (deg; empty when none).
    pub beta_deg: Option<f64>,
}

/// Profile rows of every trial.
pub fn profile_rows(results: &[crate::trial::TrialResult]) -> Vec<ProfileRow> {
    let w = 1.0 / crate::trial::PROFILE_BINS as f64;
    results
        .iter()
        .flat_map(|r| {
            let m = &r.metrics;
            r.beta_profile
                .iter()
                .enumerate()
                .map(move |(k, &b)| ProfileRow {
                    scheme: m.scheme.name().to_string(),
                    subject: m.subject,
                    trial: m.trial,
                    progress_lo: k as f64 * w,
                    progress_hi: (k + 1) as f64 * w,
                    beta_deg: b.is_finite().then_some(b),
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::StepTiming;

    fn metrics(scheme: Scheme, time_s: f64) -> TrialMetrics {
        TrialMetrics {
            scheme,
            backend: Backend::QP_GOLDFARB_IDNANI,
            subject: 0,
            trial: 0,
            seed: 0,
            success: true,
            timed_out: false,
            time_s,
            position_error_mm: 1.0,
            orientation_error_deg: 1.0,
            path_length_m: 0.5,
            energy_j: 1.0,
            effort_force_ns: 10.0,
            effort_torque_nms: 1.0,
            orientation_error_on_arrival_deg: 5.0,
            infeasible_steps: 0,
            settle_s: 0.0,
            settle_timed_out: false,
            mode_switches: 0,
            beta_last10_mean_deg: 80.0,
            beta_last10_sd_deg: 5.0,
            beta_approach_mean_deg: 85.0,
            beta_approach_abs_dev_deg: 5.0,
            beta_approach_samples_excluded: 0,
            beta_initial_deg: 54.0,
            max_cone_violation_mm: 0.0,
            joint_clipping_steps: 0,
            solver_failures: 0,
            tcp_limited_steps: 0,
            timing: StepTiming::default(),
        }
    }

    #[test]
    fn every_paired_metric_is_a_summary_metric() {
        for l in PAIRED_METRICS {
            assert!(summary_metric(l).is_some(), "{l}");
        }
    }

    #[test]
    fn wilcoxon_matches_scipy() {
        // scipy.stats.wilcoxon(x, zero_method="wilcox", correction=False, method="approx")
        let x = [
            1.5, -0.5, 2.0, 3.0, 0.0, 1.5, -1.0, 2.5, 0.5, 4.0, -2.0, 1.0,
        ];
        assert!(
            (wilcoxon_p(&x) - 0.06780732044118261).abs() < 1e-6,
            "{}",
            wilcoxon_p(&x)
        );
        assert_eq!(wilcoxon_p(&[0.0, 0.0]), 1.0);
    }

    #[test]
    fn pairs_are_matched_by_subject_and_trial() {
        let mut rows = Vec::new();
        for (s, (a, b)) in [(10.0, 12.0), (20.0, 19.0), (30.0, 35.0)]
            .into_iter()
            .enumerate()
        {
            let mut x = metrics(Scheme::Ivf, a);
            x.subject = s;
            let mut y = metrics(Scheme::Svf, b);
            y.subject = 2 - s; // listed in another order: must still pair by subject
            rows.push(x);
            rows.push(y);
        }
        // Svf rows carry the times of subject 2 - s: pairs are (10, 35), (20, 19), (30, 12).
        let p = paired(&rows, Scheme::Ivf, Scheme::Svf, |m| m.time_s).unwrap();
        assert_eq!(p.n, 3);
        assert_eq!(p.median_diff, -1.0); // diffs 25, -1, -18
        assert!((p.a_lower - 1.0 / 3.0).abs() < 1e-12);
        assert!(p.ci.0 <= p.median_diff && p.median_diff <= p.ci.1);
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
