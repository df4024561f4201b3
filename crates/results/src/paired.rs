//! Paired comparisons of two schemes on one metric, subjects as the unit: the trials both ran
//! with the same subject, trial and noise, each subject's mean difference, their median with a
//! subject bootstrap interval and the exact signed-rank test.

use crate::metric::Metric;
use crate::stats::median_iqr;
use crate::TrialRow;
use ivf_control::Scheme;

/// A paired comparison of scheme `b` against scheme `a` on one metric, over the trials both ran
/// with the same (subject, trial), hence the same operator and noise. The unit of analysis is
/// the subject (a subject's trials are not independent): each subject's mean difference, their
/// median, a bootstrap over subjects and an exact signed-rank test on them; the trial-level
/// figures are secondary, with the intra-class correlation that says how far they overstate
/// the evidence.
#[derive(Clone, Debug, PartialEq)]
pub struct Paired {
    /// Subjects with at least one pair.
    pub subjects: usize,
    /// Pairs.
    pub n: usize,
    /// Median over subjects of each subject's mean `b - a`.
    pub median_diff: f64,
    /// Bootstrap 95 % interval of that median, subjects resampled (2000 resamples, fixed seed).
    pub ci: (f64, f64),
    /// Two-sided Wilcoxon signed-rank p of the subjects' mean differences
    /// ([`stats::wilcoxon_p`](crate::stats::wilcoxon_p): exact up to 50 subjects).
    pub wilcoxon_p: f64,
    /// Fraction of pairs in which `a` is lower (better for times and errors).
    pub a_lower: f64,
    /// Trial level: the median of all pairs' differences.
    pub trial_median_diff: f64,
    /// Trial level: the signed-rank p with every pair counted as independent.
    pub trial_wilcoxon_p: f64,
    /// ICC(1) of the pairs' differences by subject (NaN with one trial per subject).
    pub icc: f64,
    /// Pairs with a right-censored value on either side (a time that ran into its time-out:
    /// a lower bound). None is left out: each counts by [`censored_difference`].
    pub censored: usize,
    /// Of those, the pairs whose difference has no known sign, counted as ties (zero).
    pub ties: usize,
}

/// What censoring left of a pair's difference `y - x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Censoring {
    /// A side was censored.
    pub censored: bool,
    /// The sign is unknown: the difference was set to zero (a tie).
    pub tie: bool,
}

/// The difference `y - x` of a pair whose values may be right-censored (a censored value is a
/// lower bound: a time that ran into its time-out). Known when neither is; when the censored
/// side is already the larger, `y - x` bounds the difference and its sign is known (a time-out
/// against a finish is worse than every finish); otherwise the sign is unknown and the pair is
/// a tie, zero (Gehan's rule). Never dropped.
pub fn censored_difference(
    (x, x_censored): (f64, bool),
    (y, y_censored): (f64, bool),
) -> (f64, Censoring) {
    let (d, tie) = match (x_censored, y_censored) {
        (false, false) => (y - x, false),
        (false, true) if y >= x => (y - x, false),
        (true, false) if y <= x => (y - x, false),
        _ => (0.0, true),
    };
    let censored = x_censored || y_censored;
    (d, Censoring { censored, tie })
}

/// Pair the trials of `a` and `b` by (subject, trial) and compare `metric` (a censored value,
/// for a time that ran into its time-out, counts by [`censored_difference`]).
pub fn paired(rows: &[TrialRow], a: Scheme, b: Scheme, metric: Metric) -> Option<Paired> {
    use std::collections::BTreeMap;
    let mut by_subject: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    let (mut censored, mut ties) = (0, 0);
    for ra in rows.iter().filter(|m| m.scheme == a) {
        if let Some(rb) = rows
            .iter()
            .find(|m| m.scheme == b && (m.subject, m.trial) == (ra.subject, ra.trial))
        {
            let (x, y) = (metric.value(ra), metric.value(rb));
            if x.is_finite() && y.is_finite() {
                let (d, c) =
                    censored_difference((x, metric.is_censored(ra)), (y, metric.is_censored(rb)));
                censored += usize::from(c.censored);
                ties += usize::from(c.tie);
                by_subject.entry(ra.subject).or_default().push(d);
            }
        }
    }
    paired_of(by_subject, censored, ties)
}

/// The subject-level comparison of differences grouped by subject (`censored` and `ties`:
/// how censoring counted in them); `None` without any.
pub fn paired_of(
    by_subject: std::collections::BTreeMap<usize, Vec<f64>>,
    censored: usize,
    ties: usize,
) -> Option<Paired> {
    if by_subject.is_empty() {
        return None;
    }
    let groups: Vec<Vec<f64>> = by_subject.into_values().collect();
    let d: Vec<f64> = groups.iter().flatten().copied().collect();
    let means: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| vec![g.iter().sum::<f64>() / g.len() as f64])
        .collect();
    let subject_means: Vec<f64> = means.iter().map(|m| m[0]).collect();
    let median = |v: &[f64]| median_iqr(v).0;
    let ci = crate::stats::cluster_bootstrap_ci(&means, median, 2000, 0x1f5e_eb00)
        .expect("at least one subject");
    Some(Paired {
        subjects: groups.len(),
        n: d.len(),
        median_diff: median(&subject_means),
        ci,
        wilcoxon_p: crate::stats::wilcoxon_p(&subject_means),
        a_lower: d.iter().filter(|x| **x > 0.0).count() as f64 / d.len() as f64,
        trial_median_diff: median(&d),
        trial_wilcoxon_p: crate::stats::wilcoxon_p(&d),
        icc: crate::stats::icc1(&groups),
        censored,
        ties,
    })
}

/// `other - ivf` on `metric`, as the summary tables compare it.
pub fn against_ivf(rows: &[TrialRow], other: Scheme, metric: Metric) -> Option<Paired> {
    paired(rows, Scheme::Ivf, other, metric)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_censored_difference_is_a_bound_of_known_sign_or_a_tie() {
        let known = |d: f64| {
            (
                d,
                Censoring {
                    censored: false,
                    tie: false,
                },
            )
        };
        assert_eq!(
            censored_difference((10.0, false), (12.0, false)),
            known(2.0)
        );
        // A time-out above the other's finish: at least that much worse.
        let bound = |d: f64| {
            (
                d,
                Censoring {
                    censored: true,
                    tie: false,
                },
            )
        };
        assert_eq!(
            censored_difference((10.0, false), (60.0, true)),
            bound(50.0)
        );
        assert_eq!(
            censored_difference((60.0, true), (10.0, false)),
            bound(-50.0)
        );
        // Below it, or both censored: the sign is unknown.
        let tie = (
            0.0,
            Censoring {
                censored: true,
                tie: true,
            },
        );
        assert_eq!(censored_difference((10.0, false), (5.0, true)), tie);
        assert_eq!(censored_difference((5.0, true), (10.0, false)), tie);
        assert_eq!(censored_difference((60.0, true), (60.0, true)), tie);
    }

    #[test]
    fn pairs_count_their_censoring_skip_undefined_values_and_ties_are_not_wins() {
        use crate::fixture::metrics;
        let row = |scheme, subject, trial, time: f64, timed_out| TrialRow {
            subject,
            trial,
            timed_out,
            ..metrics(scheme, time)
        };
        let rows = vec![
            // Subject 0: S-VF 2 s slower, then a tie.
            row(Scheme::Ivf, 0, 0, 10.0, false),
            row(Scheme::Svf, 0, 0, 12.0, false),
            row(Scheme::Ivf, 0, 1, 10.0, false),
            row(Scheme::Svf, 0, 1, 10.0, false),
            // Subject 1: S-VF timed out above I-VF's finish (a bound), then both timed out (a tie).
            row(Scheme::Ivf, 1, 0, 10.0, false),
            row(Scheme::Svf, 1, 0, 60.0, true),
            row(Scheme::Ivf, 1, 1, 60.0, true),
            row(Scheme::Svf, 1, 1, 60.0, true),
            // Subject 2: an undefined value on one side leaves the pair out.
            row(Scheme::Ivf, 2, 0, f64::NAN, false),
            row(Scheme::Svf, 2, 0, 11.0, false),
        ];
        let p = paired(&rows, Scheme::Ivf, Scheme::Svf, Metric::TimeS).unwrap();
        assert_eq!((p.subjects, p.n, p.censored, p.ties), (2, 4, 2, 1));
        // Differences 2, 0, 50, 0: two of four pairs have S-VF above I-VF (a tie is no win).
        assert_eq!(p.a_lower, 0.5);
    }
}
