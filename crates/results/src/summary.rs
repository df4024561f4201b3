//! `summary.json`: the statistics of `summary.txt` as data, so that tables and figures read
//! them instead of computing them again. Per scheme every metric's median and IQR and the
//! time to target's Kaplan-Meier median, the paired comparisons against I-VF, and each claim's
//! outcome on the run. Undefined statistics are `null`.

use crate::claim::{evaluate, Outcome, TrialTable, Verdict};
use crate::design::Design;
use crate::metric::Metric;
use crate::paired::against_ivf;
use crate::report::{of_scheme, timed, CLAIM_ALPHA, PAIRED_METRICS, SUMMARY_METRICS};
use crate::stats::median_iqr;
use crate::TrialRow;
use ivf_control::Scheme;
use serde::{Deserialize, Serialize};

/// The format marker of `summary.json`.
pub const SUMMARY_SCHEMA: &str = "ivf-summary/2";
/// Its file name in an experiment folder.
pub const SUMMARY_JSON: &str = "summary.json";

/// A number that may be undefined: `null` in JSON.
pub type Maybe = Option<f64>;

fn defined(x: f64) -> Maybe {
    x.is_finite().then_some(x)
}

/// Median and interquartile range of one metric over a scheme's trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// The metric (its column).
    pub metric: String,
    /// Trials with a defined value.
    pub n: usize,
    /// Median.
    pub median: Maybe,
    /// First quartile.
    pub q1: Maybe,
    /// Third quartile.
    pub q3: Maybe,
}

/// One scheme's trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SchemeSummary {
    /// The scheme.
    pub scheme: Scheme,
    /// Its trials.
    pub trials: usize,
    /// Trials that reached the target within the success thresholds.
    pub successes: usize,
    /// Trials that ran into the time-out.
    pub timeouts: usize,
    /// Kaplan-Meier median of the time to target (s; null when fewer than half arrived).
    pub time_km_median_s: Maybe,
    /// Restricted mean time to target up to the time-out (s).
    pub time_restricted_mean_s: Maybe,
    /// The summary table's metrics, in its order.
    pub metrics: Vec<Spread>,
}

/// A paired comparison `scheme - ivf` on one metric, subjects as the unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairedSummary {
    /// The scheme compared with I-VF.
    pub scheme: Scheme,
    /// The metric (its column).
    pub metric: String,
    /// Subjects with a pair.
    pub subjects: usize,
    /// Pairs.
    pub n: usize,
    /// Pairs with a time-out (kept as bounds).
    pub censored: usize,
    /// Of those, pairs of unknown sign, counted as ties.
    pub ties: usize,
    /// Median over subjects of the subject's mean difference.
    pub median_diff: Maybe,
    /// Lower end of its subject bootstrap 95 % interval.
    pub ci_lo: Maybe,
    /// Upper end.
    pub ci_hi: Maybe,
    /// Exact signed-rank p over subjects.
    pub p: Maybe,
}

/// A claim's outcome on this run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimSummary {
    /// Its place in the experiment's `[[claims]]`.
    pub claim: usize,
    /// The paper's statement.
    pub paper: String,
    /// The metric.
    pub metric: String,
    /// `scheme - against`, or the scheme.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// Subjects with a usable trial or pair.
    pub subjects: usize,
    /// The effect (median over subjects).
    pub effect: Maybe,
    /// Lower end of its 95 % interval.
    pub ci_lo: Maybe,
    /// Upper end.
    pub ci_hi: Maybe,
    /// Exact signed-rank p (null for a level claim).
    pub p: Maybe,
    /// The verdict on this run (`supported`, `contradicted`, `inconclusive`).
    pub verdict: String,
}

/// An experiment run's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// [`SUMMARY_SCHEMA`].
    pub schema: String,
    /// The experiment's name.
    pub experiment: String,
    /// Subjects.
    pub subjects: usize,
    /// Trials per subject and scheme.
    pub trials: usize,
    /// The experiment's seed.
    pub seed: u64,
    /// Per scheme, in the experiment's order.
    pub schemes: Vec<SchemeSummary>,
    /// The paired comparisons against I-VF (none without I-VF).
    pub paired: Vec<PairedSummary>,
    /// The claims at significance [`CLAIM_ALPHA`].
    pub claims: Vec<ClaimSummary>,
}

fn verdict_name(v: Verdict) -> String {
    v.to_string()
}

impl Summary {
    /// The summary of experiment `e`'s rows.
    pub fn of(e: &Design, rows: &[TrialRow]) -> Self {
        let schemes = e
            .schemes
            .iter()
            .map(|&sc| {
                let trials = of_scheme(rows, sc);
                let km = crate::survival::kaplan_meier(&timed(rows, sc));
                SchemeSummary {
                    scheme: sc,
                    trials: trials.len(),
                    successes: trials.iter().filter(|m| m.success).count(),
                    timeouts: trials.iter().filter(|m| m.timed_out).count(),
                    time_km_median_s: km.median().and_then(defined),
                    time_restricted_mean_s: defined(km.restricted_mean(e.timeout_s)),
                    metrics: SUMMARY_METRICS
                        .iter()
                        .map(|&m| {
                            let v: Vec<f64> = trials.iter().map(|t| m.value(t)).collect();
                            let (median, q1, q3) = median_iqr(&v);
                            Spread {
                                metric: m.column().into(),
                                n: v.iter().filter(|x| x.is_finite()).count(),
                                median: defined(median),
                                q1: defined(q1),
                                q3: defined(q3),
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        let mut paired = Vec::new();
        if e.schemes.contains(&Scheme::Ivf) {
            for &other in e.schemes.iter().filter(|&&s| s != Scheme::Ivf) {
                for m in PAIRED_METRICS {
                    if let Some(p) = against_ivf(rows, other, m) {
                        paired.push(PairedSummary {
                            scheme: other,
                            metric: m.column().into(),
                            subjects: p.subjects,
                            n: p.n,
                            censored: p.censored,
                            ties: p.ties,
                            median_diff: defined(p.median_diff),
                            ci_lo: defined(p.ci.0),
                            ci_hi: defined(p.ci.1),
                            p: defined(p.wilcoxon_p),
                        });
                    }
                }
            }
        }
        let table = TrialTable::of(rows);
        let claims = e
            .claims
            .iter()
            .enumerate()
            .filter_map(|(k, c)| {
                let o: Outcome = table
                    .as_ref()
                    .ok()
                    .and_then(|t| t.rows(&c.metric).ok())
                    .map(|r| evaluate(c, &r, CLAIM_ALPHA))?;
                Some(ClaimSummary {
                    claim: k,
                    paper: c.paper.clone(),
                    metric: c.metric.clone(),
                    comparison: c.comparison(),
                    expect: c.expectation(),
                    subjects: o.subjects,
                    effect: defined(o.effect),
                    ci_lo: defined(o.ci.0),
                    ci_hi: defined(o.ci.1),
                    p: defined(o.p),
                    verdict: verdict_name(o.verdict),
                })
            })
            .collect();
        Summary {
            schema: SUMMARY_SCHEMA.into(),
            experiment: e.name.clone(),
            subjects: e.subjects,
            trials: e.trials,
            seed: e.seed,
            schemes,
            paired,
            claims,
        }
    }

    /// The summary as the text of `summary.json`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }

    /// A `summary.json` read back; an error names what is wrong (another schema, a field).
    pub fn from_json(text: &str) -> Result<Self, String> {
        let s: Summary = serde_json::from_str(text).map_err(|e| format!("not a summary: {e}"))?;
        if s.schema != SUMMARY_SCHEMA {
            return Err(format!(
                "schema {:?}, expected {SUMMARY_SCHEMA:?}",
                s.schema
            ));
        }
        Ok(s)
    }

    /// One scheme's spread of `metric`.
    pub fn spread(&self, scheme: Scheme, metric: Metric) -> Option<&Spread> {
        self.schemes
            .iter()
            .find(|s| s.scheme == scheme)?
            .metrics
            .iter()
            .find(|m| m.metric == metric.column())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::{design, metrics};

    #[test]
    fn the_summary_holds_the_texts_figures_and_reads_back() {
        let e = design(&[Scheme::Ivf, Scheme::Svf]);
        let mut rows = Vec::new();
        for (subject, (ivf, svf)) in [(10.0, 13.0), (12.0, 18.0)].into_iter().enumerate() {
            for (scheme, t) in [(Scheme::Ivf, ivf), (Scheme::Svf, svf)] {
                rows.push(TrialRow {
                    subject,
                    ..metrics(scheme, t)
                });
            }
        }
        let s = Summary::of(&e, &rows);
        assert_eq!(s.schemes.len(), e.schemes.len());
        // The medians are the summary table's.
        for sc in &s.schemes {
            let times: Vec<f64> = of_scheme(&rows, sc.scheme)
                .iter()
                .map(|m| m.time_s)
                .collect();
            let (median, q1, q3) = median_iqr(&times);
            let t = s.spread(sc.scheme, Metric::TimeS).unwrap();
            assert_eq!(
                (t.median, t.q1, t.q3, t.n),
                (Some(median), Some(q1), Some(q3), 2)
            );
            assert_eq!(sc.trials, 2);
        }
        assert_eq!(s.claims.len(), e.claims.len());
        assert!(s.paired.iter().all(|p| p.scheme != Scheme::Ivf));
        let text = s.to_json();
        assert_eq!(Summary::from_json(&text).unwrap(), s);
        let e = Summary::from_json(&text.replacen(SUMMARY_SCHEMA, "ivf-summary/0", 1)).unwrap_err();
        assert!(e.contains("ivf-summary/0"), "{e}");
        let e = Summary::from_json(&text.replacen("\"seed\"", "\"seeds\"", 1)).unwrap_err();
        assert!(e.contains("seeds"), "{e}");
    }
}
