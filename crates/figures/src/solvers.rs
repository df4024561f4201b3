//! Solver comparison: a Dolan-More performance profile (share of problems each solver solves
//! within a factor tau of the fastest) and the median runtime per problem family, from results
//! rows in qpbenchmark's columns (`ivf bench-problems`, qpbenchmark's own results CSV).

use super::plot::{legend, palette, sample, svg, Drawn};
use super::Figure;
use ivf_results::Error;
use plotters::prelude::*;
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};

/// The columns the figure reads (qpbenchmark's names).
#[derive(Clone, Debug, Deserialize)]
pub struct ResultRow {
    /// Problem name; its family is the part before the first `/` (or the `family` column).
    pub problem: String,
    /// Solver name.
    pub solver: String,
    /// Settings level (`default`, `high_accuracy`, `low_accuracy`).
    pub settings: String,
    /// Runtime (s).
    pub runtime: Option<f64>,
    /// Whether the solver found a solution (`true`/`false`, or pandas' `True`/`False`).
    #[serde(deserialize_with = "any_case_bool")]
    pub found: Option<bool>,
    /// Problem family, when the file has the column.
    #[serde(default)]
    pub family: Option<String>,
}

/// A boolean as Rust (`true`) or pandas (`True`) writes it; empty is `None`.
fn any_case_bool<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
    let s: Option<String> = Option::deserialize(d)?;
    match s.as_deref().map(str::trim) {
        None | Some("") => Ok(None),
        Some(v) if v.eq_ignore_ascii_case("true") => Ok(Some(true)),
        Some(v) if v.eq_ignore_ascii_case("false") => Ok(Some(false)),
        Some(v) => Err(serde::de::Error::custom(format!(
            "found = {v:?}: expected true or false"
        ))),
    }
}

impl ResultRow {
    fn family(&self) -> String {
        self.family
            .clone()
            .unwrap_or_else(|| self.problem.split('/').next().unwrap_or("").to_string())
    }
    fn solved_time(&self) -> Option<f64> {
        match (self.found, self.runtime) {
            (Some(true), Some(t)) if t.is_finite() && t > 0.0 => Some(t),
            _ => None,
        }
    }
}

/// Performance profile per solver: sorted ratios to the best solved runtime of each problem
/// (unsolved: infinite), and the number of problems.
pub fn profiles(rows: &[ResultRow]) -> (BTreeMap<String, Vec<f64>>, usize) {
    let mut best: BTreeMap<&str, f64> = BTreeMap::new();
    let problems: BTreeSet<&str> = rows.iter().map(|r| r.problem.as_str()).collect();
    for r in rows {
        if let Some(t) = r.solved_time() {
            let b = best.entry(&r.problem).or_insert(f64::INFINITY);
            *b = b.min(t);
        }
    }
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in rows {
        let ratio = match (r.solved_time(), best.get(r.problem.as_str())) {
            (Some(t), Some(b)) => t / b,
            _ => f64::INFINITY,
        };
        out.entry(r.solver.clone()).or_default().push(ratio);
    }
    for v in out.values_mut() {
        v.sort_by(f64::total_cmp);
    }
    (out, problems.len())
}

/// Draw `solvers.svg` from the rows of one settings level.
pub fn draw(rows: &[ResultRow], sources: &str) -> Result<Figure, Error> {
    let level = if rows.iter().any(|r| r.settings == "default") {
        "default".to_string()
    } else {
        rows.first().map(|r| r.settings.clone()).unwrap_or_default()
    };
    let rows: Vec<ResultRow> = rows
        .iter()
        .filter(|r| r.settings == level)
        .cloned()
        .collect();
    let (prof, n_problems) = profiles(&rows);
    let tau_max = prof
        .values()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .fold(2.0f64, f64::max)
        * 1.2;
    let families: Vec<String> = rows
        .iter()
        .map(ResultRow::family)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let solvers: Vec<String> = prof.keys().cloned().collect();
    let times: Vec<f64> = rows.iter().filter_map(ResultRow::solved_time).collect();
    let (tmin, tmax) = times
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &t| (a.min(t), b.max(t)));
    let (tmin, tmax) = if tmin.is_finite() {
        (tmin * 1e6 / 2.0, tmax * 1e6 * 2.0)
    } else {
        (0.1, 10.0)
    };
    let svg = svg("solvers.svg", (1200, 500), |root| -> Drawn {
        let (title, body) = root.split_vertically(36);
        title.titled(
            &format!("Solvers on {n_problems} problems, settings {level}"),
            ("sans-serif", 18),
        )?;
        let (left, right) = body.split_horizontally(620);
        let mut ch = ChartBuilder::on(&left)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d((1f64..tau_max).log_scale(), 0f64..1.02f64)?;
        ch.configure_mesh()
            .x_desc("tau: runtime / fastest runtime on the problem")
            .y_desc("share of problems solved within tau")
            .draw()?;
        for (i, (s, ratios)) in prof.iter().enumerate() {
            let c = palette(i);
            let n = ratios.len().max(1) as f64;
            // A staircase: after the k-th smallest ratio, k of n problems are within tau.
            let mut pts = vec![(1.0, 0.0)];
            for (k, r) in ratios.iter().enumerate().filter(|(_, r)| r.is_finite()) {
                pts.push((*r, k as f64 / n));
                pts.push((*r, (k + 1) as f64 / n));
            }
            let last = pts.last().map_or(0.0, |p| p.1);
            pts.push((tau_max, last));
            ch.draw_series(LineSeries::new(pts, c.stroke_width(2)))?
                .label(s.clone())
                .legend(sample(c.stroke_width(2)));
        }
        legend(&mut ch, SeriesLabelPosition::LowerRight)?;
        let nf = families.len().max(1);
        let mut ch = ChartBuilder::on(&right)
            .margin(14)
            .x_label_area_size(110)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5f64..(nf as f64 - 0.5), (tmin..tmax).log_scale())?;
        let fam = families.clone();
        ch.configure_mesh()
            .disable_x_mesh()
            .x_labels(nf.max(2))
            .x_label_formatter(&move |x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < fam.len() {
                    fam[i as usize].trim_start_matches("ivf_").to_string()
                } else {
                    String::new()
                }
            })
            .x_label_style(
                ("sans-serif", 12)
                    .into_font()
                    .transform(plotters::style::FontTransform::Rotate90),
            )
            .y_desc("median runtime of solved problems (us)")
            .draw()?;
        for (i, s) in solvers.iter().enumerate() {
            let c = palette(i);
            let dx = 0.6 * (i as f64 / solvers.len().max(1) as f64 - 0.5);
            let pts: Vec<(f64, f64)> = families
                .iter()
                .enumerate()
                .filter_map(|(k, f)| {
                    let mut t: Vec<f64> = rows
                        .iter()
                        .filter(|r| &r.solver == s && &r.family() == f)
                        .filter_map(ResultRow::solved_time)
                        .collect();
                    t.sort_by(f64::total_cmp);
                    (!t.is_empty()).then(|| (k as f64 + dx, t[t.len() / 2] * 1e6))
                })
                .collect();
            ch.draw_series(pts.into_iter().map(|p| Circle::new(p, 5, c.filled())))?;
        }
        Ok(())
    })?;
    Ok(Figure {
        file: "solvers.svg".into(),
        title: "Solver comparison".into(),
        svg,
        caption: format!(
            "From {sources}. Left: Dolan-More performance profile (a problem counts for a solver when it is found, at its runtime over the fastest solver's on that problem). Right: median runtime per problem family and solver (same colours). Runtimes are each source's own: see the solver comparison table for which are wall times."
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(problem: &str, solver: &str, t: f64, found: bool) -> ResultRow {
        ResultRow {
            problem: problem.into(),
            solver: solver.into(),
            settings: "default".into(),
            runtime: Some(t),
            found: Some(found),
            family: None,
        }
    }

    #[test]
    fn profile_ratios_are_to_the_fastest_solver_of_each_problem() {
        let rows = [
            row("f/p1", "a", 1.0, true),
            row("f/p1", "b", 2.0, true),
            row("f/p2", "a", 3.0, false),
            row("f/p2", "b", 1.5, true),
        ];
        let (p, n) = profiles(&rows);
        assert_eq!(n, 2);
        assert_eq!(p["a"], vec![1.0, f64::INFINITY]);
        assert_eq!(p["b"], vec![1.0, 2.0]);
        assert_eq!(rows[0].family(), "f");
    }
}
