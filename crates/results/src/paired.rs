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
    /// Pairs left out because a trial of either scheme was not kept (for times: it timed out,
    /// so its time is censored and the difference unknown).
    pub dropped: usize,
}

/// Pair the trials of `a` and `b` by (subject, trial) and compare `metric`.
pub fn paired(rows: &[TrialRow], a: Scheme, b: Scheme, metric: Metric) -> Option<Paired> {
    paired_where(rows, a, b, metric, |_| true)
}

/// [`paired`] over the pairs whose trials both satisfy `keep` (the rest counted as dropped).
pub fn paired_where(
    rows: &[TrialRow],
    a: Scheme,
    b: Scheme,
    metric: Metric,
    keep: fn(&TrialRow) -> bool,
) -> Option<Paired> {
    use std::collections::BTreeMap;
    let mut by_subject: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    let mut dropped = 0;
    for ra in rows.iter().filter(|m| m.scheme == a) {
        if let Some(rb) = rows
            .iter()
            .find(|m| m.scheme == b && (m.subject, m.trial) == (ra.subject, ra.trial))
        {
            if !(keep(ra) && keep(rb)) {
                dropped += 1;
                continue;
            }
            let (x, y) = (metric.value(ra), metric.value(rb));
            if x.is_finite() && y.is_finite() {
                by_subject.entry(ra.subject).or_default().push(y - x);
            }
        }
    }
    paired_of(by_subject, dropped)
}

/// The subject-level comparison of differences grouped by subject (`dropped`: the pairs left
/// out before); `None` without any.
pub fn paired_of(
    by_subject: std::collections::BTreeMap<usize, Vec<f64>>,
    dropped: usize,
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
        dropped,
    })
}

/// `other - ivf` on `metric` as the summary tables compare it: a trial's own time is censored
/// by its time-out, so a pair with a time-out is dropped from the time (and only there).
pub fn against_ivf(rows: &[TrialRow], other: Scheme, metric: Metric) -> Option<Paired> {
    let keep: fn(&TrialRow) -> bool = if metric == Metric::TimeS {
        |m| !m.timed_out
    } else {
        |_| true
    };
    paired_where(rows, Scheme::Ivf, other, metric, keep)
}
