//! A claim's data subject by subject ([`ClaimData`], one run's), and its test on one run or on a
//! pool of runs ([`test()`]: a factor level's seeds, subjects nested in seeds and resampled within
//! their seed), with the verdict of an interval ([`interval_verdict`]).

use super::{Claim, ClaimRow, Expect, Verdict, MIN_SUBJECTS};
use crate::paired::censored_difference;
use crate::stats::{median_iqr, sd, stratified_bootstrap_ci, wilcoxon_p};

/// Bootstrap resamples of every interval.
pub const RESAMPLES: usize = 2000;
/// The bootstrap's seed: every claim and level resamples the same stream.
pub const BOOTSTRAP_SEED: u64 = 0x1f5e_eb00;

/// One subject's share of a claim in one run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SubjectShare {
    /// The pairs' differences `scheme - against` (a censored pair by [`censored_difference`]).
    pub diffs: Vec<f64>,
    /// `scheme`'s finite values (a censored time as the bound it is).
    pub values: Vec<f64>,
    /// `against`'s finite values.
    pub against: Vec<f64>,
}

/// A claim's data in one run: its subjects' shares (in subject order), and how censoring
/// counted in them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClaimData {
    /// Every subject with a row of the claim's schemes.
    pub subjects: Vec<SubjectShare>,
    /// Pairs (a claim on one scheme: trials) with a censored value, kept as bounds.
    pub censored: usize,
    /// Of those pairs, the ones of unknown sign, counted as ties (zero).
    pub ties: usize,
}

/// The shares of `rows` for `claim` (pairs by subject and trial).
pub fn data(claim: &Claim, rows: &[ClaimRow]) -> ClaimData {
    use std::collections::BTreeMap;
    let mut by: BTreeMap<usize, SubjectShare> = BTreeMap::new();
    let (mut censored, mut ties) = (0, 0);
    for r in rows.iter().filter(|r| r.value.is_finite()) {
        if r.scheme == claim.scheme {
            by.entry(r.subject).or_default().values.push(r.value);
            if claim.against.is_none() {
                censored += usize::from(r.censored);
            }
        } else if Some(r.scheme) == claim.against {
            by.entry(r.subject).or_default().against.push(r.value);
        }
    }
    if let Some(against) = claim.against {
        for b in rows.iter().filter(|r| r.scheme == against) {
            let Some(a) = rows
                .iter()
                .find(|r| r.scheme == claim.scheme && (r.subject, r.trial) == (b.subject, b.trial))
            else {
                continue;
            };
            if a.value.is_finite() && b.value.is_finite() {
                // A time-out is a censored time in its pair, never dropped.
                let (d, c) = censored_difference((b.value, b.censored), (a.value, a.censored));
                censored += usize::from(c.censored);
                ties += usize::from(c.tie);
                by.entry(a.subject).or_default().diffs.push(d);
            }
        }
    }
    ClaimData {
        subjects: by.into_values().collect(),
        censored,
        ties,
    }
}

/// A claim's effect on a set of runs, subjects as the unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Test {
    /// Subjects the effect stands on (over all runs).
    pub subjects: usize,
    /// The fewest of them in one run.
    pub fewest: usize,
    /// Pairs (or trials) they hold.
    pub n: usize,
    /// Pairs (or trials) with a censored value, kept as bounds.
    pub censored: usize,
    /// Of those, the ties.
    pub ties: usize,
    /// The effect ([`effect`]).
    pub effect: f64,
    /// Its bootstrap 95 % interval, subjects resampled within their run.
    pub ci: (f64, f64),
    /// Exact (up to 50 subjects) two-sided signed-rank p of the subjects' mean differences;
    /// NaN for a claim that is not a difference.
    pub p: f64,
    /// [`Expect::Equivalent`]: the margin in the metric's unit (NaN for the others).
    pub margin: f64,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Whether a subject counts for the claim: it has what the claim's effect is made of.
fn counts(claim: &Claim, s: &SubjectShare) -> bool {
    match claim.expect {
        Expect::Higher | Expect::Lower | Expect::Equivalent => !s.diffs.is_empty(),
        Expect::Within => !s.values.is_empty(),
        Expect::Ratio | Expect::Wider => !s.values.is_empty() && !s.against.is_empty(),
    }
}

/// The claim's effect on a sample of subjects: the median of their mean differences (a
/// difference claim), of their mean values ([`Expect::Within`]), the ratio of the medians of
/// their means ([`Expect::Ratio`]), or the ratio of the standard deviations over their trials
/// ([`Expect::Wider`]).
pub fn effect(claim: &Claim, sample: &[&SubjectShare]) -> f64 {
    let median_of = |f: fn(&SubjectShare) -> &[f64]| {
        median_iqr(&sample.iter().map(|s| mean(f(s))).collect::<Vec<_>>()).0
    };
    match claim.expect {
        Expect::Higher | Expect::Lower | Expect::Equivalent => median_of(|s| &s.diffs),
        Expect::Within => median_of(|s| &s.values),
        Expect::Ratio => median_of(|s| &s.values) / median_of(|s| &s.against),
        Expect::Wider => {
            let of = |f: fn(&SubjectShare) -> &[f64]| {
                sd(sample.iter().flat_map(|s| f(s).iter().copied()))
            };
            of(|s| &s.values) / of(|s| &s.against)
        }
    }
}

/// The claim's effect on the runs `runs` pooled (each run a stratum of the bootstrap); `None`
/// when no subject counts.
pub fn test(claim: &Claim, runs: &[&ClaimData]) -> Option<Test> {
    let strata: Vec<Vec<&SubjectShare>> = runs
        .iter()
        .map(|d| d.subjects.iter().filter(|s| counts(claim, s)).collect())
        .collect();
    let all: Vec<&SubjectShare> = strata.iter().flatten().copied().collect();
    if all.is_empty() {
        return None;
    }
    let ci = stratified_bootstrap_ci(&strata, |s| effect(claim, s), RESAMPLES, BOOTSTRAP_SEED)?;
    let difference = matches!(
        claim.expect,
        Expect::Higher | Expect::Lower | Expect::Equivalent
    );
    let p = if difference {
        wilcoxon_p(&all.iter().map(|s| mean(&s.diffs)).collect::<Vec<_>>())
    } else {
        f64::NAN
    };
    let margin = match claim.margin {
        Some(m) => {
            let base: Vec<f64> = runs
                .iter()
                .flat_map(|d| d.subjects.iter().flat_map(|s| s.against.iter().copied()))
                .collect();
            m * median_iqr(&base).0.abs()
        }
        None => f64::NAN,
    };
    Some(Test {
        subjects: all.len(),
        fewest: strata.iter().map(Vec::len).min().unwrap_or(0),
        n: all
            .iter()
            .map(|s| {
                if difference {
                    s.diffs.len()
                } else {
                    s.values.len()
                }
            })
            .sum(),
        censored: runs.iter().map(|d| d.censored).sum(),
        ties: runs.iter().map(|d| d.ties).sum(),
        effect: effect(claim, &all),
        ci,
        p,
        margin,
    })
}

/// What the interval of `t` says of the claim: [`Verdict::Supported`] when it lies where the
/// claim says (above 0 for higher, inside the margin, the range or the ratio's band, above 1 for
/// a wider spread), [`Verdict::Contradicted`] when it lies wholly on the other side, else
/// [`Verdict::Inconclusive`]; [`Verdict::Underpowered`] when a run holds fewer than
/// [`MIN_SUBJECTS`].
pub fn interval_verdict(claim: &Claim, t: &Test) -> Verdict {
    if t.fewest < MIN_SUBJECTS {
        return Verdict::Underpowered;
    }
    let (lo, hi) = t.ci;
    // Wholly above or below a bound, strictly: an interval that touches it says nothing.
    let beyond = |bound: f64, claimed_above: bool| match (lo > bound, hi < bound) {
        (true, _) if claimed_above => Verdict::Supported,
        (_, true) if !claimed_above => Verdict::Supported,
        (true, _) | (_, true) => Verdict::Contradicted,
        _ => Verdict::Inconclusive,
    };
    let inside = |a: f64, b: f64| {
        if lo >= a && hi <= b {
            Verdict::Supported
        } else if hi < a || lo > b {
            Verdict::Contradicted
        } else {
            Verdict::Inconclusive
        }
    };
    match claim.expect {
        Expect::Higher => beyond(0.0, true),
        Expect::Lower => beyond(0.0, false),
        Expect::Wider => beyond(1.0, true),
        Expect::Equivalent => {
            // Inside the open margin supports it; wholly beyond it on one side contradicts.
            if lo > -t.margin && hi < t.margin {
                Verdict::Supported
            } else if lo > t.margin || hi < -t.margin {
                Verdict::Contradicted
            } else {
                Verdict::Inconclusive
            }
        }
        Expect::Within => {
            let [a, b] = claim.range.unwrap_or([f64::NAN; 2]);
            inside(a, b)
        }
        Expect::Ratio => {
            let [a, b] = claim.ratio_band();
            inside(a, b)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::claim;
    use ivf_control::Scheme;

    /// `subjects` x `trials` rows where S-VF's value is I-VF's times `scale` plus `shift`.
    fn rows(subjects: usize, trials: usize, scale: f64, shift: f64) -> Vec<ClaimRow> {
        let mut v = Vec::new();
        for s in 0..subjects {
            for t in 0..trials {
                let base = 10.0 + s as f64 + 0.5 * t as f64;
                for (scheme, value) in [(Scheme::Ivf, base), (Scheme::Svf, base * scale + shift)] {
                    v.push(ClaimRow {
                        scheme,
                        subject: s,
                        trial: t,
                        censored: false,
                        value,
                    });
                }
            }
        }
        v
    }

    #[test]
    fn a_ratio_is_of_the_medians_and_judged_against_its_band() {
        let c = claim(Expect::Ratio);
        let d = data(&c, &rows(10, 3, 1.5, 0.0));
        let t = test(&c, &[&d]).unwrap();
        assert!((t.effect - 1.5).abs() < 1e-12 && t.p.is_nan(), "{t:?}");
        assert_eq!(interval_verdict(&c, &t), Verdict::Supported);
        // Slower, but at 1.05x: the direction holds, the paper's figure does not.
        let d = data(&c, &rows(10, 3, 1.05, 0.0));
        let t = test(&c, &[&d]).unwrap();
        assert_eq!(interval_verdict(&c, &t), Verdict::Contradicted);
        assert_eq!(
            interval_verdict(
                &claim(Expect::Higher),
                &test(
                    &claim(Expect::Higher),
                    &[&data(&claim(Expect::Higher), &rows(10, 3, 1.05, 0.0))]
                )
                .unwrap()
            ),
            Verdict::Supported
        );
    }

    #[test]
    fn a_spread_is_the_ratio_of_the_standard_deviations() {
        let c = Claim {
            expect: Expect::Wider,
            ..claim(Expect::Higher)
        };
        // S-VF = 3 x I-VF - 20: three times the spread, whatever the shift.
        let t = test(&c, &[&data(&c, &rows(10, 3, 3.0, -20.0))]).unwrap();
        assert!((t.effect - 3.0).abs() < 1e-12, "{t:?}");
        assert_eq!(interval_verdict(&c, &t), Verdict::Supported);
        let t = test(&c, &[&data(&c, &rows(10, 3, 0.5, 5.0))]).unwrap();
        assert_eq!(interval_verdict(&c, &t), Verdict::Contradicted);
        let t = test(&c, &[&data(&c, &rows(10, 3, 1.0, 0.0))]).unwrap();
        // The same spread: an interval at 1 is on neither side.
        assert!((t.effect - 1.0).abs() < 1e-12);
        assert_eq!(interval_verdict(&c, &t), Verdict::Inconclusive);
    }

    #[test]
    fn pooled_runs_count_every_subject_and_resample_within_each_run() {
        let c = claim(Expect::Higher);
        // Two seeds: one with a clear effect, one with none; pooled, 20 subjects.
        let a = data(&c, &rows(10, 2, 1.0, 1.0));
        let b = data(&c, &rows(10, 2, 1.0, 0.0));
        let t = test(&c, &[&a, &b]).unwrap();
        assert_eq!((t.subjects, t.fewest, t.n), (20, 10, 40));
        // Half the subjects at +1, half at 0: the median between them.
        assert!((t.effect - 0.5).abs() < 1e-12, "{t:?}");
        // Each resample keeps ten of each seed, so the median stays between the two.
        assert!(t.ci.0 >= 0.0 && t.ci.1 <= 1.0, "{t:?}");
        // A run of seven subjects makes the pool underpowered, whatever the rest.
        let small = data(&c, &rows(7, 2, 1.0, 1.0));
        let t = test(&c, &[&a, &small]).unwrap();
        assert_eq!(t.fewest, 7);
        assert_eq!(interval_verdict(&c, &t), Verdict::Underpowered);
        assert!(test(&c, &[&ClaimData::default()]).is_none());
    }

    #[test]
    fn an_interval_decides_only_wholly_on_one_side() {
        use Verdict::*;
        let t = |lo: f64, hi: f64, margin: f64| Test {
            subjects: 10,
            fewest: 10,
            n: 30,
            censored: 0,
            ties: 0,
            effect: 0.5 * (lo + hi),
            ci: (lo, hi),
            p: f64::NAN,
            margin,
        };
        let within = Claim {
            against: None,
            range: Some([1.0, 2.0]),
            ..claim(Expect::Within)
        };
        let wider = Claim {
            expect: Expect::Wider,
            ..claim(Expect::Higher)
        };
        let cases = [
            (claim(Expect::Higher), (0.1, 0.5), Supported),
            (claim(Expect::Higher), (-0.5, -0.1), Contradicted),
            (claim(Expect::Higher), (-0.1, 0.5), Inconclusive),
            (claim(Expect::Higher), (0.0, 0.5), Inconclusive),
            (claim(Expect::Higher), (-0.5, 0.0), Inconclusive),
            (claim(Expect::Lower), (-0.5, -0.1), Supported),
            (claim(Expect::Lower), (0.1, 0.5), Contradicted),
            (claim(Expect::Lower), (-0.5, 0.0), Inconclusive),
            (wider.clone(), (1.1, 1.5), Supported),
            (wider.clone(), (0.5, 0.8), Contradicted),
            (wider.clone(), (0.5, 1.5), Inconclusive),
            (wider.clone(), (1.0, 1.5), Inconclusive),
            (within.clone(), (1.0, 2.0), Supported),
            (within.clone(), (0.5, 0.9), Contradicted),
            (within.clone(), (2.1, 3.0), Contradicted),
            (within.clone(), (0.5, 1.5), Inconclusive),
            (within.clone(), (1.5, 2.5), Inconclusive),
            // Touching the range from outside is not beyond it.
            (within.clone(), (0.5, 1.0), Inconclusive),
            (within.clone(), (2.0, 2.5), Inconclusive),
            (claim(Expect::Ratio), (1.21, 1.79), Supported),
            (claim(Expect::Ratio), (1.0, 1.19), Contradicted),
            (claim(Expect::Ratio), (1.81, 2.0), Contradicted),
            (claim(Expect::Ratio), (1.1, 1.5), Inconclusive),
        ];
        for (c, (lo, hi), want) in cases {
            assert_eq!(
                interval_verdict(&c, &t(lo, hi, f64::NAN)),
                want,
                "{:?} [{lo}, {hi}]",
                c.expect
            );
        }
        // An equivalence: inside the open margin, or wholly beyond it on either side.
        let eq = claim(Expect::Equivalent);
        for ((lo, hi), want) in [
            ((-0.9, 0.9), Supported),
            ((-1.0, 0.9), Inconclusive),
            ((1.1, 2.0), Contradicted),
            ((-2.0, -1.1), Contradicted),
            ((0.5, 1.5), Inconclusive),
            // At the margin's edge: neither inside it nor beyond it.
            ((-0.9, 1.0), Inconclusive),
            ((1.0, 2.0), Inconclusive),
            ((-2.0, -1.0), Inconclusive),
        ] {
            assert_eq!(interval_verdict(&eq, &t(lo, hi, 1.0)), want, "[{lo}, {hi}]");
        }
        let small = Test {
            fewest: MIN_SUBJECTS - 1,
            ..t(0.1, 0.5, f64::NAN)
        };
        assert_eq!(
            interval_verdict(&claim(Expect::Higher), &small),
            Underpowered
        );
        let enough = Test {
            fewest: MIN_SUBJECTS,
            ..small
        };
        assert_eq!(interval_verdict(&claim(Expect::Higher), &enough), Supported);
    }

    #[test]
    fn the_data_keep_every_subject_and_count_censoring_by_claim() {
        let row = |scheme, subject, trial, value: f64, censored| ClaimRow {
            scheme,
            subject,
            trial,
            censored,
            value,
        };
        let rows = [
            row(Scheme::Ivf, 0, 0, 10.0, false),
            row(Scheme::Svf, 0, 0, 60.0, true),
            row(Scheme::Ivf, 0, 1, 10.0, false),
            row(Scheme::Svf, 0, 1, f64::NAN, false),
            // Subject 1 has I-VF trials only; subject 2 S-VF only.
            row(Scheme::Ivf, 1, 0, 12.0, false),
            row(Scheme::Svf, 2, 0, 13.0, true),
        ];
        let c = claim(Expect::Higher);
        let d = data(&c, &rows);
        assert_eq!(d.subjects.len(), 3);
        assert_eq!(d.subjects[0].diffs, vec![50.0]);
        assert_eq!(d.subjects[0].values, vec![60.0]);
        assert_eq!(d.subjects[0].against, vec![10.0, 10.0]);
        assert_eq!((d.censored, d.ties), (1, 0));
        // Only a subject with a pair counts for a difference.
        let t = test(&c, &[&d]).unwrap();
        assert_eq!((t.subjects, t.n), (1, 1));
        // A ratio needs both schemes' values; a level claim the scheme's only, each censored
        // value counted once.
        let r = test(
            &claim(Expect::Ratio),
            &[&data(&claim(Expect::Ratio), &rows)],
        )
        .unwrap();
        assert_eq!(r.subjects, 1);
        assert!((r.effect - 6.0).abs() < 1e-12, "{r:?}");
        let within = Claim {
            against: None,
            range: Some([0.0, 100.0]),
            ..claim(Expect::Within)
        };
        let w = data(&within, &rows);
        assert_eq!((w.censored, w.ties), (2, 0));
        let t = test(&within, &[&w]).unwrap();
        assert_eq!((t.subjects, t.n), (2, 2));
    }
}
