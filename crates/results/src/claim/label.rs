//! A claim's label across the levels of its factors, from each level's pooled interval
//! ([`super::pool::interval_verdict`]): the word says why a claim does not hold where it does
//! not.

use super::Verdict;
use serde::Serialize;

/// What a claim comes to over every level it was judged at.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Label {
    /// Every level's interval on the claimed side.
    Supported,
    /// Every level's interval on the other side.
    Contradicted,
    /// Some levels decide and others do not say the same: the sign changes between levels, or
    /// it is contradicted at some and undecided at the rest. The parameters whose levels
    /// separate the two.
    DependsOn(Vec<String>),
    /// No level contradicts it and some cannot tell (or the design is too small): the
    /// smallest effect every undecided level could have detected ([`crate::stats::detectable_effect`]).
    Underpowered(f64),
    /// An outcome the model cannot produce, declared with the claim: the reason.
    OutsideModel(String),
}

impl std::fmt::Display for Label {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Label::Supported => f.write_str("supported"),
            Label::Contradicted => f.write_str("contradicted"),
            Label::DependsOn(p) => write!(f, "depends on {}", p.join(", ")),
            Label::Underpowered(_) => f.write_str("underpowered"),
            Label::OutsideModel(_) => f.write_str("outside the model"),
        }
    }
}

/// One level of a claim: its sweep, its factor settings (`key`, `value`) and its pooled verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The sweep the level belongs to: levels compare within their sweep, where a factor the
    /// sweep does not vary is at its default.
    pub sweep: String,
    /// The factor settings of the level (none for a sweep of seeds only).
    pub settings: Vec<(String, String)>,
    /// The verdict of the level's pooled interval.
    pub verdict: Verdict,
    /// The smallest effect the level's design detects ([`crate::stats::detectable_effect`]).
    pub detectable: f64,
}

/// The settings `key = value; ...` of a level as pairs.
pub fn settings(level: &str) -> Vec<(String, String)> {
    level
        .split("; ")
        .filter_map(|kv| kv.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// The parameters that separate the levels `a` from the levels `b`: within each sweep that has
/// levels of both, the factors whose values differ between the two; when no sweep has both, the
/// factors of the sweeps either has. In order of first appearance; "the seed" when none does.
fn separating(a: &[&Level], b: &[&Level]) -> Vec<String> {
    fn values<'a>(of: &[&'a Level], sweep: &str, key: &str) -> Vec<&'a str> {
        let mut v: Vec<&str> = of
            .iter()
            .filter(|l| l.sweep == sweep)
            .flat_map(|l| l.settings.iter())
            .filter(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }
    let mut named: Vec<String> = Vec::new();
    let mut add = |k: &str| {
        if !named.iter().any(|n| n == k) {
            named.push(k.to_string());
        }
    };
    let both: Vec<&str> = a
        .iter()
        .map(|l| l.sweep.as_str())
        .filter(|s| b.iter().any(|l| l.sweep == *s))
        .collect();
    for l in a.iter().chain(b) {
        if !both.contains(&l.sweep.as_str()) && !both.is_empty() {
            continue;
        }
        for (k, _) in &l.settings {
            if both.is_empty() || values(a, &l.sweep, k) != values(b, &l.sweep, k) {
                add(k);
            }
        }
    }
    if named.is_empty() {
        vec!["the seed".into()]
    } else {
        named
    }
}

/// The label of a claim over its `levels` (`outside`: the reason declared with the claim, if
/// any). An underpowered level counts as undecided.
pub fn label(levels: &[Level], outside: Option<&str>) -> Label {
    if let Some(why) = outside {
        return Label::OutsideModel(why.to_string());
    }
    let of = |v: Verdict| -> Vec<&Level> { levels.iter().filter(|l| l.verdict == v).collect() };
    let (s, c) = (of(Verdict::Supported), of(Verdict::Contradicted));
    let undecided: Vec<&Level> = levels
        .iter()
        .filter(|l| matches!(l.verdict, Verdict::Inconclusive | Verdict::Underpowered))
        .collect();
    match (s.is_empty(), c.is_empty(), undecided.is_empty()) {
        (false, true, true) => Label::Supported,
        (true, false, true) => Label::Contradicted,
        (false, false, _) => Label::DependsOn(separating(&s, &c)),
        (true, false, false) => Label::DependsOn(separating(&c, &undecided)),
        _ => Label::Underpowered(
            undecided
                .iter()
                .map(|l| l.detectable)
                .fold(f64::NAN, f64::max),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Verdict::*;

    fn level(text: &str, verdict: Verdict) -> Level {
        let sweep = text.split(" = ").next().unwrap_or("").to_string();
        Level {
            sweep,
            settings: settings(text),
            verdict,
            detectable: text.len() as f64 * 0.1,
        }
    }

    #[test]
    fn the_label_says_why_a_claim_does_not_hold() {
        let all = |v| {
            vec![
                level("beta.k = 0.2", v),
                level("beta.k = 1.0", v),
                level("operator.push = coordinated", v),
            ]
        };
        assert_eq!(label(&all(Supported), None), Label::Supported);
        assert_eq!(label(&all(Contradicted), None), Label::Contradicted);
        assert_eq!(
            label(&all(Supported), Some("the cone funnels")).to_string(),
            "outside the model"
        );
        // The sign changes with the push strategy only.
        let grid = [
            level("operator.push = distance; beta.k = 0.2", Supported),
            level("operator.push = distance; beta.k = 5.0", Supported),
            level("operator.push = coordinated; beta.k = 0.2", Contradicted),
            level("operator.push = coordinated; beta.k = 5.0", Contradicted),
        ];
        assert_eq!(
            label(&grid, None),
            Label::DependsOn(vec!["operator.push".into()])
        );
        // Contradicted at some levels and undecided at the rest: it depends too.
        let mixed = [
            level("beta.k = 0.2", Contradicted),
            level("beta.k = 1.0", Inconclusive),
        ];
        assert_eq!(label(&mixed, None).to_string(), "depends on beta.k");
        // Supported where decided, undecided elsewhere: underpowered, with the largest of the
        // undecided levels' detectable effects.
        let weak = [
            level("beta.k = 0.2", Supported),
            level("beta.k = 1.0", Inconclusive),
            level("operator.push = distance", Underpowered),
        ];
        match label(&weak, None) {
            Label::Underpowered(d) => assert!((d - 2.4).abs() < 1e-12, "{d}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(label(&[], None), Label::Underpowered(d) if d.is_nan()));
        // Two sweeps of seeds only that disagree: nothing but the seed separates them.
        assert_eq!(
            label(&[level("", Supported), level("", Contradicted)], None).to_string(),
            "depends on the seed"
        );
        // A factor held at its default in another sweep does not separate anything: only the
        // grip, whose sweep has levels of both kinds.
        let sweeps = [
            level("guidance.cone = 15", Supported),
            level("guidance.cone = 60", Supported),
            Level {
                sweep: "grip".into(),
                ..level("operator.grip = +z", Supported)
            },
            Level {
                sweep: "grip".into(),
                ..level("operator.grip = -x", Contradicted)
            },
        ];
        assert_eq!(label(&sweeps, None).to_string(), "depends on operator.grip");
        // Supported in one sweep, contradicted in another: both sweeps' factors.
        let apart = [
            level("guidance.cone = 15", Supported),
            level("operator.grip = -x", Contradicted),
        ];
        assert_eq!(
            label(&apart, None).to_string(),
            "depends on guidance.cone, operator.grip"
        );
    }
}
