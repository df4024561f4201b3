//! Forest plots of the verdicts, one per claim: each factor level's pooled effect with its 95 %
//! interval (`levels.csv` of `ivf sweep verdicts`), coloured by the level's verdict, against the
//! claim's reference (0, the margin, the range, the ratio's band or a spread ratio of 1).

use super::plot::{padded_range, svg, Drawn};
use super::Figure;
use ivf_results::Error;
use plotters::prelude::*;
use serde::Deserialize;

/// The columns of a `levels.csv` row a forest plot draws.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct LevelRow {
    /// The base experiment.
    pub experiment: String,
    /// The claim's place in its experiment.
    pub claim: usize,
    /// The paper's statement.
    pub paper: String,
    /// The comparison.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// The sweep.
    pub sweep: String,
    /// The level's factor settings.
    pub level: String,
    /// The pooled effect.
    pub effect: f64,
    /// Its interval's lower end.
    pub ci_lo: f64,
    /// Its upper end.
    pub ci_hi: f64,
    /// The reference's lower end.
    pub reference_lo: f64,
    /// Its upper end.
    pub reference_hi: f64,
    /// The level's verdict.
    pub verdict: String,
}

fn verdict_color(v: &str) -> RGBColor {
    match v {
        "supported" => RGBColor(0, 130, 60),
        "contradicted" => RGBColor(200, 30, 30),
        "underpowered" => RGBColor(170, 170, 170),
        _ => RGBColor(60, 60, 60),
    }
}

/// A level's name on the axis: its settings without their sections, or the sweep's name.
fn name(r: &LevelRow) -> String {
    if r.level.is_empty() {
        return r.sweep.clone();
    }
    r.level
        .split("; ")
        .map(|kv| match kv.split_once(" = ") {
            Some((k, v)) => format!("{} = {v}", k.split_once('.').map_or(k, |(_, rest)| rest)),
            None => kv.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The claims of `rows` by (experiment, claim), in order of first appearance.
pub fn claims(rows: &[LevelRow]) -> Vec<Vec<&LevelRow>> {
    let mut keys: Vec<(&str, usize)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.experiment.as_str(), r.claim)) {
            keys.push((&r.experiment, r.claim));
        }
    }
    keys.into_iter()
        .map(|(e, k)| {
            rows.iter()
                .filter(|r| r.experiment == e && r.claim == k)
                .collect()
        })
        .collect()
}

/// The forest plot of one claim's levels (`forest-EXPERIMENT-K.svg`, K from 1).
pub fn draw(levels: &[&LevelRow]) -> Result<Figure, Error> {
    let first = levels
        .first()
        .ok_or_else(|| Error::input("a forest plot needs at least one level"))?;
    let file = format!("forest-{}-{}.svg", first.experiment, first.claim + 1);
    let finite = |x: f64| x.is_finite().then_some(x);
    let xs = levels
        .iter()
        .flat_map(|r| [r.ci_lo, r.ci_hi, r.effect, r.reference_lo, r.reference_hi])
        .filter_map(finite);
    let x = padded_range(xs);
    let n = levels.len();
    let names: Vec<String> = levels.iter().map(|r| name(r)).collect();
    let height = 110 + 22 * n as u32;
    let title = format!(
        "{} claim {}: {} ({} {})",
        first.experiment,
        first.claim + 1,
        first.paper,
        first.comparison,
        first.expect
    );
    let drawn = svg(&file, (1000, height), |root| -> Drawn {
        let mut ch = ChartBuilder::on(root)
            .caption(&title, ("sans-serif", 15))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(330)
            .build_cartesian_2d(x.clone(), (0..n as i32).into_segmented())?;
        // Levels top down: the first level on the top row.
        let row = |k: usize| SegmentValue::CenterOf((n - 1 - k) as i32);
        ch.configure_mesh()
            .label_style(("sans-serif", 13))
            .disable_y_mesh()
            .y_labels(n)
            .y_label_formatter(&|y| match y {
                SegmentValue::CenterOf(k) if (*k as usize) < n => {
                    names[n - 1 - *k as usize].clone()
                }
                _ => String::new(),
            })
            .x_desc("pooled effect over the level's seeds, 95 % interval (subjects resampled within their seed)")
            .draw()?;
        // The reference: a line at a point, a band for an interval.
        let (lo, hi) = (first.reference_lo, first.reference_hi);
        if lo.is_finite() && hi.is_finite() {
            let band = RGBColor(60, 90, 200);
            let (bottom, top) = (SegmentValue::Exact(0), SegmentValue::Exact(n as i32));
            if hi > lo {
                ch.draw_series(std::iter::once(Rectangle::new(
                    [(lo, bottom.clone()), (hi, top.clone())],
                    band.mix(0.12).filled(),
                )))?;
            }
            for v in [lo, hi] {
                ch.draw_series(std::iter::once(PathElement::new(
                    vec![(v, bottom.clone()), (v, top.clone())],
                    band.stroke_width(1),
                )))?;
            }
        }
        for (k, r) in levels.iter().enumerate() {
            let y = row(k);
            let c = verdict_color(&r.verdict);
            if r.ci_lo.is_finite() && r.ci_hi.is_finite() {
                ch.draw_series(std::iter::once(PathElement::new(
                    vec![(r.ci_lo, y.clone()), (r.ci_hi, y.clone())],
                    c.stroke_width(2),
                )))?;
            }
            if r.effect.is_finite() {
                ch.draw_series(std::iter::once(Circle::new((r.effect, y), 4, c.filled())))?;
            }
        }
        Ok(())
    })?;
    Ok(Figure {
        file,
        title: format!("Verdict levels: {} claim {}", first.experiment, first.claim + 1),
        svg: drawn,
        caption: format!(
            "{}: each level's effect with its seeds' subjects pooled and its 95 % interval, green supported, red contradicted, dark grey inconclusive, light grey underpowered; the blue line or band is what the claim is read against. From levels.csv of ivf sweep verdicts.",
            first.paper
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(level: &str, effect: f64, verdict: &str) -> LevelRow {
        LevelRow {
            experiment: "exp1".into(),
            claim: 0,
            paper: "S-VF takes longer".into(),
            comparison: "svf - ivf".into(),
            expect: "> 0".into(),
            sweep: "exp1-patience".into(),
            level: level.into(),
            effect,
            ci_lo: effect - 0.5,
            ci_hi: effect + 0.5,
            reference_lo: 0.0,
            reference_hi: 0.0,
            verdict: verdict.into(),
        }
    }

    #[test]
    fn one_forest_plot_per_claim_with_every_level_named() {
        let rows = vec![
            row("operator.contact_patience_s.mean = 1.0", 2.0, "supported"),
            row(
                "operator.contact_patience_s.mean = 30.0",
                f64::NAN,
                "inconclusive",
            ),
            LevelRow {
                claim: 1,
                ..row("beta.k = 5.0", -1.0, "contradicted")
            },
        ];
        let by = claims(&rows);
        assert_eq!(by.len(), 2);
        let f = draw(&by[0]).unwrap();
        assert_eq!(f.file, "forest-exp1-1.svg");
        assert!(f.svg.contains("contact_patience_s.mean = 1.0"), "{}", f.svg);
        assert!(f.svg.contains("contact_patience_s.mean = 30.0"));
        let g = draw(&by[1]).unwrap();
        assert_eq!(g.file, "forest-exp1-2.svg");
        assert!(g.svg.contains("k = 5.0"));
        assert!(draw(&[]).is_err());
    }
}
