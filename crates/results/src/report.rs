//! Experiment statistics and reporting: median and IQR, mean and sd, the summary table per
//! scheme, and the rows of the compute-time and trajectory CSV files.

use crate::design::Design;
use crate::metric::Metric;
pub use crate::paired::{against_ivf, paired, paired_of, Paired};
pub use crate::rows::{trajectory_header, trajectory_record, ProfileRow, TimingRow};
use crate::TrialRow;
use ivf_control::Scheme;
use serde::Serialize;

pub use crate::stats::{mean_sd, median_iqr};

/// The metrics of the summary table, in its order.
pub const SUMMARY_METRICS: [Metric; 19] = [
    Metric::TimeS,
    Metric::PositionErrorMm,
    Metric::OrientationErrorDeg,
    Metric::PathLengthM,
    Metric::EnergyJ,
    Metric::EnergyApproachJ,
    Metric::EnergyContactJ,
    Metric::EnergyInPlaceJ,
    Metric::EffortForceNs,
    Metric::RotationToDoAt50Deg,
    Metric::RotationToDoAt90Deg,
    Metric::BetaApproachMeanDeg,
    Metric::BetaApproachAbsDevDeg,
    Metric::MaxConeViolationMm,
    Metric::ContactPhaseS,
    Metric::TimeAfterContactS,
    Metric::EnergyAfterContactJ,
    Metric::BetaTermSpeedMmS,
    Metric::StepTimeP50Us,
];

/// The metrics the paired table compares.
pub const PAIRED_METRICS: [Metric; 12] = [
    Metric::TimeS,
    Metric::TimeAfterContactS,
    Metric::PositionErrorMm,
    Metric::OrientationErrorDeg,
    Metric::RotationToDoAt50Deg,
    Metric::RotationToDoAt90Deg,
    Metric::EnergyJ,
    Metric::EnergyAfterContactJ,
    Metric::EnergyApproachJ,
    Metric::EnergyContactJ,
    Metric::EnergyInPlaceJ,
    Metric::EffortForceNs,
];

/// Share of a scheme's control steps above which a run warns that its steps were refused,
/// infeasible or held (the robot did not move as the scheme asked). (ours: 1 %)
pub const HELD_WARNING_SHARE: f64 = 0.01;

/// A scheme whose steps were refused, infeasible or held on more than [`HELD_WARNING_SHARE`]
/// of its steps: its results say more about the settings than about the scheme.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct HeldWarning {
    /// The scheme.
    pub scheme: Scheme,
    /// Steps refused, infeasible or held (`solver_failures`), over all its trials.
    pub held_steps: u64,
    /// Its control steps.
    pub steps: u64,
}

impl std::fmt::Display for HeldWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "warning: {}: {} of {} control steps ({:.1} %) were refused, infeasible or held (more than {} %); check the settings",
            self.scheme,
            self.held_steps,
            self.steps,
            100.0 * self.held_steps as f64 / self.steps.max(1) as f64,
            100.0 * HELD_WARNING_SHARE
        )
    }
}

/// The schemes of `rows` over the held-step share.
pub fn held_warnings(rows: &[TrialRow]) -> Vec<HeldWarning> {
    let mut out: Vec<HeldWarning> = Vec::new();
    for m in rows {
        let i = match out.iter().position(|w| w.scheme == m.scheme) {
            Some(i) => i,
            None => {
                out.push(HeldWarning {
                    scheme: m.scheme,
                    held_steps: 0,
                    steps: 0,
                });
                out.len() - 1
            }
        };
        out[i].held_steps += m.solver_failures;
        out[i].steps += m.timing.steps as u64;
    }
    out.retain(|w| w.held_steps as f64 > HELD_WARNING_SHARE * w.steps as f64);
    out
}

/// The trials of one scheme.
pub fn of_scheme(rows: &[TrialRow], scheme: Scheme) -> Vec<&TrialRow> {
    rows.iter().filter(|m| m.scheme == scheme).collect()
}

/// Median of one metric over the trials of a scheme.
pub fn scheme_median(rows: &[TrialRow], scheme: Scheme, metric: Metric) -> f64 {
    let v: Vec<f64> = of_scheme(rows, scheme)
        .into_iter()
        .map(|m| metric.value(m))
        .collect();
    median_iqr(&v).0
}

/// A scheme's times as censored observations: a timed-out trial is censored at its time.
pub fn timed(rows: &[TrialRow], scheme: Scheme) -> Vec<crate::survival::Timed> {
    of_scheme(rows, scheme)
        .into_iter()
        .map(|m| crate::survival::Timed {
            time: m.time_s,
            arrived: !m.timed_out,
        })
        .collect()
}

fn show_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// What a paired comparison of `other` against I-VF can support: only the beta-off arm
/// isolates the beta term; the others compare whole schemes.
pub fn what_it_tests(other: Scheme) -> &'static str {
    match other {
        Scheme::IvfNobeta => {
            "the beta term and its wait (the same strategy and command, the term off)"
        }
        Scheme::IvfNobetaWait => {
            "the beta term alone: the term off, the contact phase as long as I-VF's"
        }
        Scheme::Svf => {
            "moving and turning at once against one at a time, the beta term included (its share: ivf-nobeta - ivf)"
        }
        Scheme::Vf => {
            "the beta term with I-VF's contact phase (its share alone: ivf-nobeta - ivf)"
        }
        Scheme::Adm => "the fixture as a whole against free admittance",
        Scheme::Ivf => "nothing (the same scheme)",
    }
}

/// The paired comparisons the summary prints: I-VF against every other scheme of the experiment.
pub fn paired_table(e: &Design, rows: &[TrialRow]) -> String {
    let mut s = String::new();
    if !e.schemes.contains(&Scheme::Ivf) {
        return s;
    }
    for &other in e.schemes.iter().filter(|&&x| x != Scheme::Ivf) {
        s += &format!(
            "paired {other} - ivf (same subject, trial and noise): {}\n",
            what_it_tests(other)
        );
        for f in PAIRED_METRICS {
            let name = f.label();
            if let Some(p) = against_ivf(rows, other, f) {
                let dropped = censoring_note(p.censored, p.ties);
                s += &format!(
                    "  {name:<24} median {:+.3} [95% CI {:+.3}, {:+.3}] over {} subjects, exact p {}, ivf lower in {:.0}% of {} pairs{dropped}; trials: median {:+.3}, p {}, ICC {:.2}\n",
                    p.median_diff,
                    p.ci.0,
                    p.ci.1,
                    p.subjects,
                    show_p(p.wilcoxon_p),
                    p.a_lower * 100.0,
                    p.n,
                    p.trial_median_diff,
                    show_p(p.trial_wilcoxon_p),
                    p.icc
                );
            }
        }
    }
    s
}

/// What censoring did to a comparison, as a note (empty when nothing was censored).
fn censoring_note(censored: usize, ties: usize) -> String {
    match (censored, ties) {
        (0, _) => String::new(),
        (c, 0) => format!(" ({c} with a time-out, counted as at least its limit)"),
        (c, t) => format!(
            " ({c} with a time-out, counted as at least its limit; {t} of unknown sign as ties)"
        ),
    }
}

/// Significance level of the claims' verdicts. (ours)
pub const CLAIM_ALPHA: f64 = 0.05;

/// The experiment's claims judged on this run alone (subject level); whether a verdict holds
/// across seeds and parameters is `ivf sweep verdicts`' question.
pub fn claims_table(e: &Design, rows: &[TrialRow]) -> String {
    if e.claims.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "claims on this run (subject level, alpha {CLAIM_ALPHA}; across seeds and parameters: ivf sweep verdicts):\n"
    );
    let table = crate::claim::TrialTable::of(rows);
    for c in &e.claims {
        let outcome = table
            .as_ref()
            .map_err(Clone::clone)
            .and_then(|t| t.rows(&c.metric))
            .map(|r| crate::claim::evaluate(c, &r, CLAIM_ALPHA));
        let shown = match outcome {
            Ok(o) if o.subjects == 0 => "no usable trials: inconclusive".to_string(),
            Ok(o) => format!(
                "{:+.3} [{:+.3}, {:+.3}], p {}, {} subjects{}: {}",
                o.effect,
                o.ci.0,
                o.ci.1,
                if o.p.is_nan() {
                    "-".into()
                } else {
                    show_p(o.p)
                },
                o.subjects,
                censoring_note(o.censored, o.ties),
                o.verdict
            ),
            Err(err) => format!("not judged: {}", err.0),
        };
        s += &format!(
            "  {}: {} {} {}: {shown}\n",
            c.paper,
            c.metric,
            c.comparison(),
            c.expectation()
        );
    }
    s
}

/// The summary table of one experiment: the reachable beta range, per scheme successes and
/// median \[IQR\] of every metric, failures and clipping, the paired differences and the
/// paper's figures.
pub fn summary(e: &Design, rows: &[TrialRow]) -> String {
    let mut s = format!(
        "\n== {} ({}): {} subjects x {} trials, simulated operators\n",
        e.name, e.description, e.subjects, e.trials
    );
    for line in &e.settings {
        s += line;
        s += "\n";
    }
    s += &format!("{:<26}", "median [IQR]");
    for sc in &e.schemes {
        s += &format!(" {:>24}", sc.name());
    }
    s += "\n";
    let by: Vec<Vec<&TrialRow>> = e.schemes.iter().map(|&sc| of_scheme(rows, sc)).collect();
    s += &format!("{:<26}", "success");
    for b in &by {
        let ok = b.iter().filter(|m| m.success).count();
        s += &format!(" {:>24}", format!("{ok}/{}", b.len()));
    }
    s += "\n";
    // Time-outs are censored times: the Kaplan-Meier median and the mean capped at the limit.
    s += &format!("{:<26}", "time, censored (s)");
    for &sc in &e.schemes {
        let km = crate::survival::kaplan_meier(&timed(rows, sc));
        let median = km.median().map_or("-".to_string(), |m| format!("{m:.3}"));
        s += &format!(
            " {:>24}",
            format!("KM {median}, RM {:.3}", km.restricted_mean(e.timeout_s))
        );
    }
    s += "\n";
    for f in SUMMARY_METRICS {
        s += &format!("{:<26}", f.label());
        for b in &by {
            let v: Vec<f64> = b.iter().map(|m| f.value(m)).collect();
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
        let t = b.iter().filter(|m| m.contact_timed_out).count();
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
        let t = |sc| scheme_median(rows, sc, Metric::TimeS);
        s += &format!(
            "time ratio svf / ivf (medians): {:.2}\n",
            t(Scheme::Svf) / t(Scheme::Ivf)
        );
    }
    s += &paired_table(e, rows);
    s += &claims_table(e, rows);
    s += "paper (human subjects, real robot):\n";
    for p in &e.paper {
        s += &format!("  - {p}\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::{design, metrics};
    use crate::row::{StepTiming, TrajectoryRow};

    #[test]
    fn the_numeric_metrics_are_the_number_columns_of_the_rows() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(metrics(Scheme::Ivf, 1.0)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let values: Vec<&str> = lines.next().unwrap().split(',').collect();
        let numeric = crate::row::NUMERIC_METRICS;
        for (h, v) in header.iter().zip(&values) {
            let is_number = v.parse::<f64>().is_ok();
            let is_id = ["subject", "trial", "seed"].contains(h);
            assert_eq!(numeric.contains(h), is_number && !is_id, "{h} = {v}");
        }
        assert!(numeric.iter().all(|m| header.contains(m)));
    }

    #[test]
    fn a_scheme_held_on_more_than_one_step_in_a_hundred_is_warned_of() {
        let with = |scheme, held, steps| TrialRow {
            solver_failures: held,
            timing: StepTiming {
                steps,
                ..Default::default()
            },
            ..metrics(scheme, 1.0)
        };
        let rows = [
            with(Scheme::Ivf, 10, 1000),
            with(Scheme::Ivf, 1, 1000),
            with(Scheme::Vf, 15, 1000),
            with(Scheme::Vf, 15, 1000),
            // Exactly 1 %: not more.
            with(Scheme::Adm, 10, 1000),
        ];
        let w = held_warnings(&rows);
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(
            (w[0].scheme, w[0].held_steps, w[0].steps),
            (Scheme::Vf, 30, 2000)
        );
        assert!(
            w[0].to_string()
                .contains("30 of 2000 control steps (1.5 %)"),
            "{}",
            w[0]
        );
    }

    #[test]
    fn every_paired_metric_is_a_summary_metric() {
        for m in PAIRED_METRICS {
            assert!(SUMMARY_METRICS.contains(&m), "{m}");
        }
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
        let p = paired(&rows, Scheme::Ivf, Scheme::Svf, Metric::TimeS).unwrap();
        assert_eq!(p.n, 3);
        assert_eq!(p.median_diff, -1.0); // diffs 25, -1, -18
        assert!((p.a_lower - 1.0 / 3.0).abs() < 1e-12);
        assert!(p.ci.0 <= p.median_diff && p.median_diff <= p.ci.1);
    }

    #[test]
    fn a_time_out_is_a_censored_time_in_its_pair_and_in_the_survival_table() {
        let mut rows = Vec::new();
        for (s, (a, b, out)) in [(10.0, 12.0, false), (20.0, 60.0, true), (30.0, 33.0, false)]
            .into_iter()
            .enumerate()
        {
            let mut x = metrics(Scheme::Ivf, a);
            let mut y = metrics(Scheme::Svf, b);
            (x.subject, y.subject) = (s, s);
            y.timed_out = out;
            rows.push(x);
            rows.push(y);
        }
        // The time-out stays in as at least its limit: differences 2, >= 40, 3.
        let all = paired(&rows, Scheme::Ivf, Scheme::Svf, Metric::TimeS).unwrap();
        assert_eq!((all.n, all.censored, all.ties), (3, 1, 0));
        assert_eq!(all.median_diff, 3.0);
        // Not censored by it: the energy.
        let energy = paired(&rows, Scheme::Ivf, Scheme::Svf, Metric::EnergyJ).unwrap();
        assert_eq!(energy.censored, 0);
        let t = timed(&rows, Scheme::Svf);
        assert_eq!(t.iter().filter(|o| !o.arrived).count(), 1);
        let km = crate::survival::kaplan_meier(&t);
        assert_eq!(km.median(), Some(33.0));
        // The summary prints the censored times and says how they were counted.
        let e = design(&[Scheme::Ivf, Scheme::Svf]);
        let table = paired_table(&e, &rows);
        assert!(
            table.contains("(1 with a time-out, counted as at least its limit)"),
            "{table}"
        );
        let sum = summary(&e, &rows);
        assert!(
            sum.contains("time, censored (s)") && sum.contains("KM 33.000"),
            "{sum}"
        );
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
        let e = design(&[Scheme::Ivf, Scheme::Svf, Scheme::Adm]);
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
