//! The paper's claims as tests on a run's rows: each claim of an experiment file
//! ([`Claim`]) gives, on one run, an [`Outcome`] at the subject level (each
//! subject's mean over its paired trials, the exact signed-rank p and a subject bootstrap CI);
//! over many runs the subjects of a factor level's seeds are pooled ([`pool`]) and the levels'
//! verdicts make the claim's [`label::Label`] (`ivf sweep verdicts`).

use crate::row::TrialRow;
use crate::Invalid;
use ivf_control::Scheme;

pub mod label;
pub mod pool;
mod schema;
pub use schema::{Claim, Expect};
use serde::Serialize;

/// The verdict of one claim on one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The rows bear it out at the significance level (or the CI lies where the claim says).
    Supported,
    /// The rows say the opposite at that level (or the CI lies outside the claim's interval).
    Contradicted,
    /// Neither.
    Inconclusive,
    /// Fewer subjects than [`MIN_SUBJECTS`]: too few for any verdict (a two-subject bootstrap
    /// interval covers the true median half the time; the smallest exact p of 7 subjects is
    /// 2/2^7 = 0.016), whatever the effect.
    Underpowered,
}

/// Fewer subjects than this and a run gives no verdict on a claim. (ours)
pub const MIN_SUBJECTS: usize = 8;

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Supported => "supported",
            Verdict::Contradicted => "contradicted",
            Verdict::Inconclusive => "inconclusive",
            Verdict::Underpowered => "underpowered",
        })
    }
}

/// One trial's share of a claim: its ids and the claim's metric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClaimRow {
    /// Scheme.
    pub scheme: Scheme,
    /// Subject.
    pub subject: usize,
    /// Trial.
    pub trial: usize,
    /// Its value is censored (a lower bound: a time that ran into its time-out).
    pub censored: bool,
    /// The claim's metric (NaN when undefined).
    pub value: f64,
}

/// A metric's value in a `trials.csv` field: booleans as 1 and 0, an empty or non-numeric
/// field (an undefined metric) as NaN.
pub fn metric_value(field: &str) -> f64 {
    match field {
        "true" => 1.0,
        "false" => 0.0,
        v => v.parse().unwrap_or(f64::NAN),
    }
}

/// The trial rows of one run (a `trials.csv`), read once and then asked for any metric's
/// [`ClaimRow`]s.
#[derive(Clone, Debug)]
pub struct TrialTable {
    header: csv::StringRecord,
    records: Vec<csv::StringRecord>,
    /// Scheme, subject and trial of each record.
    keys: Vec<(Scheme, usize, usize)>,
}

impl TrialTable {
    /// Read a `trials.csv`; errors name the column or line.
    pub fn from_csv<R: std::io::Read>(reader: R) -> Result<Self, Invalid> {
        let mut r = csv::Reader::from_reader(reader);
        let header = r
            .headers()
            .map_err(|e| Invalid(format!("reading the header: {e}")))?
            .clone();
        let mut table = TrialTable {
            header,
            records: Vec::new(),
            keys: Vec::new(),
        };
        let (sc, su, tr) = (
            table.column("scheme")?,
            table.column("subject")?,
            table.column("trial")?,
        );
        for (line, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| Invalid(format!("row {}: {e}", line + 1)))?;
            let bad = |what: &str, v: &str| Invalid(format!("row {}: {what} = {v:?}", line + 1));
            let scheme = rec[sc].parse().map_err(|_| bad("scheme", &rec[sc]))?;
            let subject = rec[su].parse().map_err(|_| bad("subject", &rec[su]))?;
            let trial = rec[tr].parse().map_err(|_| bad("trial", &rec[tr]))?;
            table.keys.push((scheme, subject, trial));
            table.records.push(rec);
        }
        Ok(table)
    }

    /// Trials in memory, as `trials.csv` would hold them.
    pub fn of(trials: &[TrialRow]) -> Result<Self, Invalid> {
        let mut w = csv::Writer::from_writer(Vec::new());
        for t in trials {
            w.serialize(t)
                .map_err(|e| Invalid(format!("writing a row: {e}")))?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Invalid(format!("writing the rows: {e}")))?;
        Self::from_csv(&bytes[..])
    }

    fn column(&self, name: &str) -> Result<usize, Invalid> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            Invalid(format!(
                "no column {name:?}; expected one of the trial rows' columns ({})",
                self.header.iter().collect::<Vec<_>>().join(", ")
            ))
        })
    }

    /// The rows for the claim metric `metric` (a column's name), each censored by the
    /// metric's flag column (`timed_out` for a time) where it has one.
    pub fn rows(&self, metric: &str) -> Result<Vec<ClaimRow>, Invalid> {
        let m = self.column(metric)?;
        let flag = match crate::Metric::from_column(metric).and_then(|m| m.censored_by()) {
            Some(f) => Some(self.column(f)?),
            None => None,
        };
        Ok(self
            .keys
            .iter()
            .zip(&self.records)
            .map(|(&(scheme, subject, trial), rec)| ClaimRow {
                scheme,
                subject,
                trial,
                censored: flag.is_some_and(|f| &rec[f] == "true"),
                value: metric_value(&rec[m]),
            })
            .collect())
    }
}

/// A claim's outcome on one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Subjects with at least one kept trial (or pair).
    pub subjects: usize,
    /// Trials (or pairs) kept.
    pub n: usize,
    /// Pairs (or trials) with a censored value: kept, as bounds
    /// ([`censored_difference`](crate::paired::censored_difference)).
    pub censored: usize,
    /// Of those pairs, the ones whose sign is unknown, counted as ties.
    pub ties: usize,
    /// The effect: the median over subjects of each subject's mean `scheme - against`
    /// ([`Expect::Within`]: of `scheme`'s value).
    pub effect: f64,
    /// Subject bootstrap 95 % interval of the effect.
    pub ci: (f64, f64),
    /// Exact two-sided signed-rank p of the subjects' differences (NaN for [`Expect::Within`]).
    pub p: f64,
    /// [`Expect::Equivalent`]: the margin in the metric's unit.
    pub margin: f64,
    /// What the run says.
    pub verdict: Verdict,
}

/// The claim's outcome on one run's rows at significance `alpha` (inconclusive, with no
/// subjects, when no trial or pair is usable: every pair's time censored, say). A difference
/// is judged by its exact signed-rank test; the other claims by where the interval lies
/// ([`pool::interval_verdict`]).
pub fn evaluate(claim: &Claim, rows: &[ClaimRow], alpha: f64) -> Outcome {
    evaluate_data(claim, &pool::data(claim, rows), alpha)
}

/// [`evaluate`] on a run's data already gathered ([`pool::data`]), for a caller that keeps them
/// (to pool them per level later).
pub fn evaluate_data(claim: &Claim, data: &pool::ClaimData, alpha: f64) -> Outcome {
    let Some(t) = pool::test(claim, &[data]) else {
        return Outcome::nothing(data.censored, data.ties);
    };
    let verdict = match claim.expect {
        Expect::Higher | Expect::Lower => {
            let sign = if claim.expect == Expect::Higher {
                1.0
            } else {
                -1.0
            };
            match (t.p < alpha, t.effect * sign) {
                (true, e) if e > 0.0 => Verdict::Supported,
                (true, e) if e < 0.0 => Verdict::Contradicted,
                _ => Verdict::Inconclusive,
            }
        }
        _ => pool::interval_verdict(claim, &t),
    };
    let verdict = if t.subjects < MIN_SUBJECTS {
        Verdict::Underpowered
    } else {
        verdict
    };
    Outcome {
        subjects: t.subjects,
        n: t.n,
        censored: t.censored,
        ties: t.ties,
        effect: t.effect,
        ci: t.ci,
        p: t.p,
        margin: t.margin,
        verdict,
    }
}

impl Outcome {
    /// No usable trial or pair: nothing supports or contradicts the claim.
    fn nothing(censored: usize, ties: usize) -> Self {
        Outcome {
            subjects: 0,
            n: 0,
            censored,
            ties,
            effect: f64::NAN,
            ci: (f64::NAN, f64::NAN),
            p: f64::NAN,
            margin: f64::NAN,
            verdict: Verdict::Inconclusive,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::claim;

    /// `subjects` x `trials` rows of `a` and `b` where `b`'s value is `a`'s plus `diff(subject)`.
    fn rows(subjects: usize, trials: usize, diff: impl Fn(usize) -> f64) -> Vec<ClaimRow> {
        let mut v = Vec::new();
        for s in 0..subjects {
            for t in 0..trials {
                let base = 10.0 + s as f64 + 0.1 * t as f64;
                let row = |scheme, value| ClaimRow {
                    scheme,
                    subject: s,
                    trial: t,
                    censored: false,
                    value,
                };
                v.push(row(Scheme::Ivf, base));
                v.push(row(Scheme::Svf, base + diff(s)));
            }
        }
        v
    }

    #[test]
    fn a_consistent_difference_supports_or_contradicts_by_its_sign() {
        // Ten subjects, every one 1 s slower with S-VF: the smallest exact p, 2 / 2^10.
        let r = rows(10, 3, |s| 1.0 + 0.01 * s as f64);
        let o = evaluate(&claim(Expect::Higher), &r, 0.05);
        assert_eq!((o.subjects, o.n, o.censored), (10, 30, 0));
        assert!((o.p - 2.0 / 1024.0).abs() < 1e-12, "{}", o.p);
        assert!((o.effect - 1.045).abs() < 1e-9 && o.ci.0 > 0.0, "{o:?}");
        assert_eq!(o.verdict, Verdict::Supported);
        assert_eq!(
            evaluate(&claim(Expect::Lower), &r, 0.05).verdict,
            Verdict::Contradicted
        );
        // At a level below the smallest possible p nothing is significant.
        assert_eq!(
            evaluate(&claim(Expect::Higher), &r, 0.001).verdict,
            Verdict::Inconclusive
        );
    }

    #[test]
    fn fewer_than_eight_subjects_give_no_verdict() {
        // Seven subjects all 1 s slower: the sign is plain, the design too small to say so.
        for expect in [Expect::Higher, Expect::Lower, Expect::Equivalent] {
            let o = evaluate(&claim(expect), &rows(7, 3, |_| 1.0), 0.05);
            assert_eq!(
                (o.subjects, o.verdict),
                (7, Verdict::Underpowered),
                "{expect:?}"
            );
        }
        let o = evaluate(&claim(Expect::Higher), &rows(8, 3, |_| 1.0), 0.05);
        assert_eq!((o.subjects, o.verdict), (8, Verdict::Supported));
        let level = Claim {
            against: None,
            expect: Expect::Within,
            range: Some([0.0, 100.0]),
            ..claim(Expect::Within)
        };
        assert_eq!(
            evaluate(&level, &rows(7, 1, |_| 0.0), 0.05).verdict,
            Verdict::Underpowered
        );
        assert_eq!(Verdict::Underpowered.to_string(), "underpowered");
    }

    #[test]
    fn a_field_is_a_number_a_flag_or_undefined() {
        assert_eq!(metric_value("2.5"), 2.5);
        assert_eq!(metric_value("-3"), -3.0);
        assert_eq!(metric_value("true"), 1.0);
        assert_eq!(metric_value("false"), 0.0);
        assert!(metric_value("").is_nan() && metric_value("n/a").is_nan());
    }

    #[test]
    fn significance_is_strict_and_a_zero_effect_has_no_side() {
        let r = rows(10, 3, |s| 1.0 + 0.01 * s as f64);
        // p equal to alpha is not below it.
        let smallest = 2.0 / 1024.0;
        assert_eq!(
            evaluate(&claim(Expect::Higher), &r, smallest).verdict,
            Verdict::Inconclusive
        );
        assert_eq!(
            evaluate(&claim(Expect::Higher), &r, smallest * 1.01).verdict,
            Verdict::Supported
        );
        // Eleven subjects without a difference and ten slower: significant, but the median
        // difference is 0, which says neither higher nor lower.
        let r = rows(21, 1, |s| if s < 11 { 0.0 } else { 1.0 });
        for expect in [Expect::Higher, Expect::Lower] {
            let o = evaluate(&claim(expect), &r, 0.05);
            assert!(o.p < 0.05 && o.effect == 0.0, "{o:?}");
            assert_eq!(o.verdict, Verdict::Inconclusive, "{expect:?}");
        }
    }

    #[test]
    fn a_difference_of_either_sign_is_inconclusive() {
        let r = rows(10, 2, |s| if s % 2 == 0 { 1.0 } else { -1.0 });
        let o = evaluate(&claim(Expect::Higher), &r, 0.05);
        assert!(o.p > 0.5, "{o:?}");
        assert_eq!(o.verdict, Verdict::Inconclusive);
    }

    #[test]
    fn time_outs_are_censored_times_in_their_pairs_never_dropped() {
        let mut r = rows(10, 1, |_| 1.0);
        // S-VF timed out in subject 0, its bound above I-VF's time: the sign is known.
        r[1].censored = true;
        // I-VF timed out in subject 1 below S-VF's time: the sign is unknown, a tie.
        r[2].censored = true;
        let o = evaluate(&claim(Expect::Higher), &r, 0.05);
        assert_eq!((o.subjects, o.n, o.censored, o.ties), (10, 10, 2, 1));
        assert_eq!(o.verdict, Verdict::Supported);
        // Every time censored on both sides: all ties, nothing for or against the claim.
        r.iter_mut().for_each(|x| x.censored = true);
        let o = evaluate(&claim(Expect::Higher), &r, 0.05);
        assert_eq!((o.subjects, o.ties), (10, 10));
        assert_eq!((o.effect, o.verdict), (0.0, Verdict::Inconclusive));
    }

    #[test]
    fn a_metric_is_censored_by_its_own_flag_only() {
        let mut t = crate::fixture::metrics(Scheme::Ivf, 60.0);
        t.timed_out = true;
        let table = TrialTable::of(&[t]).unwrap();
        assert!(table.rows("time_s").unwrap()[0].censored);
        assert!(table.rows("time_after_contact_s").unwrap()[0].censored);
        assert!(!table.rows("energy_j").unwrap()[0].censored);
        assert!(!table.rows("contact_phase_s").unwrap()[0].censored);
    }

    #[test]
    fn equivalence_is_judged_on_the_ci_against_the_margin() {
        // The margin is 10 % of I-VF's median time (14.55 s here): 1.455 s.
        let near = rows(10, 2, |s| 0.1 * (s as f64 - 4.5));
        let o = evaluate(&claim(Expect::Equivalent), &near, 0.05);
        assert!((o.margin - 1.455).abs() < 1e-9, "{o:?}");
        assert_eq!(o.verdict, Verdict::Supported);
        let far = rows(10, 2, |s| 3.0 + 0.1 * s as f64);
        assert_eq!(
            evaluate(&claim(Expect::Equivalent), &far, 0.05).verdict,
            Verdict::Contradicted
        );
        let wide = rows(10, 2, |s| 4.0 * (s as f64 - 4.5));
        assert_eq!(
            evaluate(&claim(Expect::Equivalent), &wide, 0.05).verdict,
            Verdict::Inconclusive
        );
    }

    #[test]
    fn a_level_is_judged_on_the_subjects_ci_against_the_range() {
        let r = rows(10, 2, |_| 0.0);
        let within = |range| Claim {
            scheme: Scheme::Ivf,
            against: None,
            expect: Expect::Within,
            range: Some(range),
            metric: "beta".into(),
            ..claim(Expect::Within)
        };
        // I-VF's subject means are 10.05 .. 19.05.
        let o = evaluate(&within([5.0, 25.0]), &r, 0.05);
        assert!(o.p.is_nan() && (o.effect - 14.55).abs() < 1e-9, "{o:?}");
        assert_eq!(o.verdict, Verdict::Supported);
        assert_eq!(
            evaluate(&within([30.0, 40.0]), &r, 0.05).verdict,
            Verdict::Contradicted
        );
        assert_eq!(
            evaluate(&within([14.0, 15.0]), &r, 0.05).verdict,
            Verdict::Inconclusive
        );
    }
}
