//! The paper's Fig. 7 (experiment 1, I-VF vs S-VF): completion time, position error and
//! orientation error per scheme, as box plots with every trial as a point and a line between
//! the paired trials (same subject, trial and noise).

use super::plot::{
    box_elements, five_numbers, jitter, padded_range, scheme_color, scheme_label, svg, Drawn,
};
use super::Figure;
use ivf_results::Error;
use plotters::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The columns of an experiment CSV the figures use.
#[derive(Clone, Debug, Deserialize)]
pub struct TrialRow {
    /// Scheme name.
    pub scheme: String,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Completion time (s).
    pub time_s: f64,
    /// Final position error (mm).
    pub position_error_mm: f64,
    /// Final orientation error (deg).
    pub orientation_error_deg: f64,
    /// beta over the approach (deg).
    pub beta_approach_mean_deg: f64,
}

/// Schemes in the order they first appear.
pub fn schemes(rows: &[TrialRow]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.scheme) {
            out.push(r.scheme.clone());
        }
    }
    out
}

/// A box-plot panel of one metric per scheme, with paired lines; `reference` draws a dashed
/// mark `(scheme index, value, label)`.
pub fn box_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    rows: &[TrialRow],
    metric: fn(&TrialRow) -> f64,
    y_desc: &str,
    reference: Option<(usize, f64, String)>,
) -> Drawn {
    let names = schemes(rows);
    let n = names.len();
    let values = rows.iter().map(metric).chain(reference.iter().map(|r| r.1));
    let mut ch = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.6f64..(n as f64 - 0.4), padded_range(values))?;
    let labels = names.clone();
    ch.configure_mesh()
        .disable_x_mesh()
        .x_labels(n.max(2))
        .x_label_formatter(&move |x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                scheme_label(&labels[i as usize])
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .draw()?;
    // Paired lines first, under the boxes: one per (subject, trial).
    let mut pairs: BTreeMap<(usize, usize), Vec<(f64, f64)>> = BTreeMap::new();
    for (k, r) in rows.iter().enumerate() {
        let i = names.iter().position(|s| *s == r.scheme).unwrap_or(0);
        let v = metric(r);
        if v.is_finite() {
            pairs
                .entry((r.subject, r.trial))
                .or_default()
                .push((i as f64 + 0.12 * jitter(k), v));
        }
    }
    for pts in pairs.values().filter(|p| p.len() > 1) {
        ch.draw_series(std::iter::once(PathElement::new(
            pts.clone(),
            BLACK.mix(0.15).stroke_width(1),
        )))?;
    }
    for (i, s) in names.iter().enumerate() {
        let c = scheme_color(s);
        let v: Vec<f64> = rows.iter().filter(|r| &r.scheme == s).map(metric).collect();
        if let Some(b) = five_numbers(&v) {
            ch.draw_series(box_elements(i as f64, 0.25, b, c))?;
        }
        ch.draw_series(
            rows.iter()
                .enumerate()
                .filter(|(_, r)| &r.scheme == s)
                .filter(|(_, r)| metric(r).is_finite())
                .map(|(k, r)| {
                    Circle::new(
                        (i as f64 + 0.12 * jitter(k), metric(r)),
                        3,
                        c.mix(0.7).filled(),
                    )
                }),
        )?;
    }
    if let Some((i, v, label)) = reference {
        // A dashed mark with its label above it (a legend box would cover the data).
        let x = i as f64;
        ch.draw_series((0..7).map(|k| {
            let a = x - 0.35 + 0.1 * k as f64;
            PathElement::new(vec![(a, v), (a + 0.06, v)], BLACK.stroke_width(3))
        }))?;
        ch.draw_series(std::iter::once(Text::new(
            label,
            (x - 0.45, v),
            ("sans-serif", 13).into_font().color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Bottom,
                ),
            ),
        )))?;
    }
    Ok(())
}

/// Draw `fig7.svg` from the rows of `exp1.csv`.
pub fn draw(rows: &[TrialRow]) -> Result<Figure, Error> {
    let names = schemes(rows);
    // The paper: "S-VF takes about 1.5x as long" as I-VF; drawn at 1.5x our I-VF median.
    let reference = match (
        names.iter().position(|s| s == "ivf"),
        names.iter().position(|s| s == "svf"),
    ) {
        (Some(_), Some(s)) => {
            let t: Vec<f64> = rows
                .iter()
                .filter(|r| r.scheme == "ivf")
                .map(|r| r.time_s)
                .collect();
            five_numbers(&t).map(|b| (s, 1.5 * b[2], "paper: 1.5x I-VF".to_string()))
        }
        _ => None,
    };
    let svg = svg("fig7.svg", (1200, 460), |root| -> Drawn {
        let (title, body) = root.split_vertically(36);
        title.titled(
            "Fig. 7 (exp1): time and final errors per scheme; lines join paired trials",
            ("sans-serif", 18),
        )?;
        let panels = body.split_evenly((1, 3));
        box_panel(
            &panels[0],
            rows,
            |r| r.time_s,
            "completion time (s)",
            reference.clone(),
        )?;
        box_panel(
            &panels[1],
            rows,
            |r| r.position_error_mm,
            "final position error (mm)",
            None,
        )?;
        box_panel(
            &panels[2],
            rows,
            |r| r.orientation_error_deg,
            "final orientation error (deg)",
            None,
        )?;
        Ok(())
    })?;
    Ok(Figure {
        file: "fig7.svg".into(),
        title: "Fig. 7: experiment 1, I-VF vs S-VF".into(),
        svg,
        caption: format!(
            "{} trials of {} schemes (simulated operators). Boxes: quartiles, Tukey whiskers; points: trials; grey lines: the same subject, trial and noise under each scheme. Black mark: the paper's \"S-VF about 1.5x as long\", drawn at 1.5x our I-VF median.",
            rows.len(),
            names.len()
        ),
    })
}
