//! The paper's claims as the experiment file states them (`[[claims]]`): a metric (a numeric
//! column of `trials.csv`), the schemes it compares and what the paper says of them, checked
//! against the experiment when it loads; [`super::evaluate`] judges them on a run's rows.

use crate::invalid::Invalid;
use crate::row::NUMERIC_METRICS;
use ivf_control::Scheme;
use serde::{Deserialize, Serialize};

/// What a claim says of `scheme` (against `against`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Expect {
    /// `scheme`'s metric above `against`'s, per subject.
    Higher,
    /// `scheme`'s metric below `against`'s, per subject.
    Lower,
    /// The two within `margin` of each other (a fraction of `against`'s median).
    Equivalent,
    /// `scheme`'s metric (its median over subjects) within `range`.
    Within,
    /// The ratio of the medians over subjects, `scheme / against`, within `tolerance` of the
    /// paper's `ratio` ("about 1.5x").
    Ratio,
    /// `scheme`'s metric spread wider than `against`'s: the ratio of their standard deviations
    /// over trials above 1 ("the largest spread").
    Wider,
}

/// One claim of the paper about an experiment, as a test on its rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// The paper's statement (from the experiment's `paper` list).
    pub paper: String,
    /// The column of `trials.csv` it is judged on.
    pub metric: String,
    /// The scheme the claim is about.
    pub scheme: Scheme,
    /// What it is compared with (none for [`Expect::Within`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub against: Option<Scheme>,
    /// What the paper says.
    pub expect: Expect,
    /// [`Expect::Equivalent`]: the largest difference that counts as equal, as a fraction of
    /// `against`'s median. (ours)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// [`Expect::Within`]: the paper's interval.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "ivf_kinematics::strict::option_array"
    )]
    pub range: Option<[f64; 2]>,
    /// [`Expect::Ratio`]: the paper's ratio `scheme / against`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<f64>,
    /// [`Expect::Ratio`]: the largest relative departure from `ratio` that counts as it, a
    /// fraction of it. (ours)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Why the model cannot produce this outcome, where it cannot (the effect is still
    /// computed and shown; the claim's label is `outside the model`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outside_model: Option<String>,
}

impl Claim {
    /// The comparison as text, e.g. `svf - ivf` or `ivf`.
    pub fn comparison(&self) -> String {
        match (self.against, self.expect) {
            (Some(a), Expect::Ratio) => format!("{} / {}", self.scheme.name(), a.name()),
            (Some(a), Expect::Wider) => format!("sd {} / sd {}", self.scheme.name(), a.name()),
            (Some(a), _) => format!("{} - {}", self.scheme.name(), a.name()),
            (None, _) => self.scheme.name().to_string(),
        }
    }

    /// What the effect is read against, `[lo, hi]`: 0 for a higher or lower difference, the
    /// margin (`margin`, in the metric's unit) either side of 0, the range, the ratio's band, or
    /// a spread ratio of 1.
    pub fn reference(&self, margin: f64) -> [f64; 2] {
        match self.expect {
            Expect::Higher | Expect::Lower => [0.0, 0.0],
            Expect::Equivalent => [-margin, margin],
            Expect::Within => self.range.unwrap_or([f64::NAN; 2]),
            Expect::Ratio => self.ratio_band(),
            Expect::Wider => [1.0, 1.0],
        }
    }

    /// [`Expect::Ratio`]: the band of ratios that count as the paper's, `ratio (1 +- tolerance)`.
    pub fn ratio_band(&self) -> [f64; 2] {
        let (r, t) = (
            self.ratio.unwrap_or(f64::NAN),
            self.tolerance.unwrap_or(f64::NAN),
        );
        [r * (1.0 - t), r * (1.0 + t)]
    }

    /// What the paper expects, as text.
    pub fn expectation(&self) -> String {
        match self.expect {
            Expect::Higher => "> 0".into(),
            Expect::Lower => "< 0".into(),
            Expect::Equivalent => format!(
                "within +-{} % of {}'s median",
                self.margin.unwrap_or(f64::NAN) * 100.0,
                self.against.map_or("", |a| a.name())
            ),
            Expect::Within => {
                let r = self.range.unwrap_or([f64::NAN; 2]);
                format!("in [{}, {}]", r[0], r[1])
            }
            Expect::Ratio => {
                let [lo, hi] = self.ratio_band();
                format!(
                    "about {} (in [{lo:.3}, {hi:.3}])",
                    ivf_kinematics::show(self.ratio.unwrap_or(f64::NAN))
                )
            }
            Expect::Wider => "> 1".into(),
        }
    }

    /// Check the claim against the experiment's schemes; the error names the field.
    pub fn validate(&self, k: usize, schemes: &[Scheme]) -> Result<(), Invalid> {
        let at = |what: String| Invalid(format!("claims[{k}] ({:?}): {what}", self.paper));
        if !NUMERIC_METRICS.contains(&self.metric.as_str()) {
            return Err(at(format!(
                "metric = {:?}: expected a numeric column of trials.csv ({})",
                ivf_kinematics::input_file::truncated(&self.metric, 40),
                NUMERIC_METRICS.join(", ")
            )));
        }
        for s in std::iter::once(self.scheme).chain(self.against) {
            if !schemes.contains(&s) {
                return Err(at(format!(
                    "scheme {s} is not among the experiment's schemes ({})",
                    schemes
                        .iter()
                        .map(|s| s.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        match (self.expect, self.against) {
            (Expect::Within, Some(a)) => {
                return Err(at(format!(
                    "against = {a} with expect = \"within\": expected no comparison scheme"
                )))
            }
            (Expect::Within, None) => {}
            (_, None) => {
                return Err(at(format!(
                    "expect = {:?} needs `against`, the scheme compared with",
                    self.expect
                )))
            }
            (_, Some(a)) if a == self.scheme => {
                return Err(at(format!(
                    "against = {a}: expected a scheme other than `scheme`"
                )))
            }
            _ => {}
        }
        if self.expect == Expect::Equivalent {
            match self.margin {
                Some(m) if m > 0.0 && m <= 1.0 => {}
                m => {
                    return Err(at(format!(
                        "margin = {}: expect = \"equivalent\" needs a margin in (0, 1] (a fraction of against's median)",
                        m.map_or("none".into(), ivf_kinematics::show)
                    )))
                }
            }
        } else if let Some(m) = self.margin {
            return Err(at(format!(
                "margin = {}: a margin belongs to expect = \"equivalent\" only",
                ivf_kinematics::show(m)
            )));
        }
        match (self.expect, self.ratio, self.tolerance) {
            (Expect::Ratio, Some(r), Some(t))
                if r.is_finite() && r > 0.0 && t > 0.0 && t < 1.0 => {}
            (Expect::Ratio, r, t) => {
                return Err(at(format!(
                    "ratio = {}, tolerance = {}: expect = \"ratio\" needs the paper's ratio (finite, > 0) and a tolerance in (0, 1) (a fraction of it)",
                    r.map_or("none".into(), ivf_kinematics::show),
                    t.map_or("none".into(), ivf_kinematics::show)
                )))
            }
            (_, None, None) => {}
            (_, r, t) => {
                return Err(at(format!(
                    "ratio = {}, tolerance = {}: a ratio and its tolerance belong to expect = \"ratio\" only",
                    r.map_or("none".into(), ivf_kinematics::show),
                    t.map_or("none".into(), ivf_kinematics::show)
                )))
            }
        }
        if let Some(why) = &self.outside_model {
            if why.trim().is_empty() || why.len() > 400 {
                return Err(at(format!(
                    "outside_model = {:?}: expected the reason the model cannot produce the outcome, 1 to 400 characters",
                    ivf_kinematics::input_file::truncated(why, 40)
                )));
            }
        }
        if self.expect != Expect::Within {
            if let Some([lo, hi]) = self.range {
                return Err(at(format!(
                    "range = [{}, {}]: a range belongs to expect = \"within\" only",
                    ivf_kinematics::show(lo),
                    ivf_kinematics::show(hi)
                )));
            }
        }
        if self.expect == Expect::Within {
            match self.range {
                Some([lo, hi]) if lo.is_finite() && hi.is_finite() && lo <= hi => {}
                r => {
                    return Err(at(format!(
                        "range = {}: expect = \"within\" needs range = [lo, hi], finite, lo <= hi",
                        r.map_or("none".into(), |[lo, hi]| format!(
                            "[{}, {}]",
                            ivf_kinematics::show(lo),
                            ivf_kinematics::show(hi)
                        ))
                    )))
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::claim;

    #[test]
    fn claims_are_checked_field_by_field_when_they_load() {
        let schemes = [Scheme::Ivf, Scheme::Svf];
        let base = "paper = \"p\"\nscheme = \"svf\"\n";
        let cases = [
            (
                "metric = \"scheme\"\nagainst = \"ivf\"\nexpect = \"higher\"",
                "metric = \"scheme\": expected a numeric column",
            ),
            (
                "metric = \"success\"\nagainst = \"ivf\"\nexpect = \"higher\"",
                "metric = \"success\"",
            ),
            (
                "metric = \"nope\"\nagainst = \"ivf\"\nexpect = \"higher\"",
                "metric = \"nope\"",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"higher\"\nrange = [1.0, 2.0]",
                "a range belongs to expect = \"within\" only",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"equivalent\"\nmargin = 1e308",
                "margin = 1e308",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"equivalent\"\nmargin = 0.0",
                "margin = 0",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"higher\"\nmargin = 0.1",
                "a margin belongs to expect = \"equivalent\" only",
            ),
            (
                "metric = \"time_s\"\nexpect = \"within\"\nrange = [2.0, 1.0]",
                "range = [2, 1]",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"ratio\"\nratio = 1.5",
                "ratio = 1.5, tolerance = none: expect = \"ratio\" needs",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"ratio\"\nratio = -1.5\ntolerance = 0.2",
                "ratio = -1.5",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"ratio\"\nratio = 1.5\ntolerance = 1.0",
                "tolerance = 1:",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"higher\"\nratio = 1.5",
                "belong to expect = \"ratio\" only",
            ),
            (
                "metric = \"time_s\"\nexpect = \"wider\"",
                "expect = Wider needs `against`",
            ),
            (
                "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"higher\"\noutside_model = \" \"",
                "outside_model = \" \": expected the reason",
            ),
        ];
        for (body, want) in cases {
            let text = format!("{base}{body}\n");
            let c: Claim = toml::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
            let e = c.validate(3, &schemes).unwrap_err().0;
            assert!(e.starts_with("claims[3] (\"p\"): "), "{e}");
            assert!(e.contains(want), "{body}: {e}");
        }
        // Three values for a range, or an unknown expectation, do not parse.
        for body in [
            "metric = \"time_s\"\nexpect = \"within\"\nrange = [1.0, 2.0, 3.0]",
            "metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"faster\"",
        ] {
            assert!(
                toml::from_str::<Claim>(&format!("{base}{body}\n")).is_err(),
                "{body}"
            );
        }
        let ok: Claim = toml::from_str(&format!(
            "{base}metric = \"time_s\"\nexpect = \"within\"\nrange = [1.0, 2.0]\n"
        ))
        .unwrap();
        ok.validate(0, &schemes).unwrap();
        let ratio: Claim = toml::from_str(&format!(
            "{base}metric = \"time_s\"\nagainst = \"ivf\"\nexpect = \"ratio\"\nratio = 1.5\ntolerance = 0.2\n"
        ))
        .unwrap();
        ratio.validate(0, &schemes).unwrap();
        assert_eq!(ratio.comparison(), "svf / ivf");
        assert_eq!(ratio.expectation(), "about 1.5 (in [1.200, 1.800])");
    }

    #[test]
    fn claims_that_cannot_be_judged_are_refused_by_field() {
        let schemes = [Scheme::Ivf, Scheme::Svf];
        assert!(claim(Expect::Higher).validate(0, &schemes).is_ok());
        let bad = [
            (
                Claim {
                    against: Some(Scheme::Vf),
                    ..claim(Expect::Higher)
                },
                "scheme vf is not among",
            ),
            (
                Claim {
                    against: None,
                    ..claim(Expect::Lower)
                },
                "needs `against`",
            ),
            (
                Claim {
                    margin: Some(-1.0),
                    ..claim(Expect::Equivalent)
                },
                "margin = -1: expect",
            ),
            (claim(Expect::Within), "against = ivf with expect"),
            (
                Claim {
                    against: None,
                    range: Some([2.0, 1.0]),
                    ..claim(Expect::Within)
                },
                "range = [2, 1]: expect",
            ),
            (
                Claim {
                    against: Some(Scheme::Svf),
                    ..claim(Expect::Higher)
                },
                "other than `scheme`",
            ),
        ];
        for (c, want) in bad {
            let e = c.validate(3, &schemes).unwrap_err().0;
            assert!(e.contains(want) && e.starts_with("claims[3]"), "{e}");
        }
    }

    #[test]
    fn every_kind_of_claim_validates_at_its_edges_and_names_its_reference() {
        let schemes = [Scheme::Ivf, Scheme::Svf];
        for expect in [
            Expect::Higher,
            Expect::Lower,
            Expect::Equivalent,
            Expect::Ratio,
        ] {
            claim(expect).validate(0, &schemes).unwrap();
        }
        let ok = |c: &Claim| c.validate(0, &schemes).is_ok();
        // The margin's edges: (0, 1].
        let margin = |m| Claim {
            margin: Some(m),
            ..claim(Expect::Equivalent)
        };
        assert!(ok(&margin(1.0)) && !ok(&margin(0.0)) && !ok(&margin(1.0 + 1e-12)));
        // A ratio above 0, a tolerance in (0, 1).
        let ratio = |r, t| Claim {
            ratio: Some(r),
            tolerance: Some(t),
            ..claim(Expect::Ratio)
        };
        assert!(ok(&ratio(1e-9, 0.5)) && !ok(&ratio(0.0, 0.5)));
        assert!(ok(&ratio(1.5, 1e-9)) && !ok(&ratio(1.5, 0.0)) && !ok(&ratio(f64::INFINITY, 0.2)));
        // A reason of 1 to 400 characters.
        let outside = |why: String| Claim {
            outside_model: Some(why),
            ..claim(Expect::Higher)
        };
        assert!(ok(&outside("x".repeat(400))) && !ok(&outside("x".repeat(401))));
        assert!(ok(&outside("x".into())) && !ok(&outside(String::new())));
        // What each kind is read against.
        assert_eq!(claim(Expect::Higher).reference(2.0), [0.0, 0.0]);
        assert_eq!(claim(Expect::Equivalent).reference(2.0), [-2.0, 2.0]);
        assert_eq!(
            Claim {
                expect: Expect::Wider,
                ..claim(Expect::Higher)
            }
            .reference(2.0),
            [1.0, 1.0]
        );
        let band = claim(Expect::Ratio).reference(2.0);
        assert!((band[0] - 1.2).abs() < 1e-12 && (band[1] - 1.8).abs() < 1e-12);
        let within = Claim {
            against: None,
            range: Some([3.0, 4.0]),
            ..claim(Expect::Within)
        };
        assert_eq!(within.reference(2.0), [3.0, 4.0]);
    }
}
