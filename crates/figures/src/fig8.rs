//! Experiment 2's TCP paths, as the paper's Fig. 9(b) draws them: projected on two sections of
//! the cone through its axis (the paper shows one), with the cone boundary, the start and the
//! target; a few trials per scheme.

use super::figure_data::{Geometry, PathRow};
use super::plot::{legend, padded_range, sample, scheme_color, scheme_label, svg, Drawn};
use super::Figure;
use ivf_results::Error;
use nalgebra::Vector3;
use plotters::prelude::*;
use std::collections::BTreeMap;

/// `(scheme, subject, trial)`.
type TrialKey = (String, usize, usize);

/// The section frame: axis `a` from start to target, `e1` horizontal (a x z, or a x x when the
/// axis is vertical), `e2 = a x e1`.
pub fn section_axes(g: &Geometry) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    let d = Vector3::from(g.target) - Vector3::from(g.start);
    let len = d.norm();
    let a = d / len;
    let e1 = {
        let c = a.cross(&Vector3::z());
        if c.norm() > 1e-6 {
            c.normalize()
        } else {
            a.cross(&Vector3::x()).normalize()
        }
    };
    (a, e1, a.cross(&e1), len)
}

/// Draw `fig8.svg`.
pub fn draw(paths: &[PathRow], g: &Geometry) -> Result<Figure, Error> {
    let (a, e1, e2, len) = section_axes(g);
    let start = Vector3::from(g.start);
    let tan = g.cone_half_angle_deg.to_radians().tan();
    // Coordinates (axial s, offset along e1, offset along e2) per trial.
    let mut trials: BTreeMap<TrialKey, Vec<(f64, f64, f64)>> = BTreeMap::new();
    for p in paths {
        let d = Vector3::new(p.x, p.y, p.z) - start;
        trials
            .entry((p.scheme.clone(), p.subject, p.trial))
            .or_default()
            .push((d.dot(&a), d.dot(&e1), d.dot(&e2)));
    }
    let mut order: Vec<String> = Vec::new();
    for p in paths {
        if !order.contains(&p.scheme) {
            order.push(p.scheme.clone());
        }
    }
    let s_range = padded_range(trials.values().flatten().map(|t| t.0).chain([0.0, len]));
    let lateral = padded_range(
        trials
            .values()
            .flatten()
            .flat_map(|t| [t.1, t.2, -t.1, -t.2])
            .chain([len * tan, -len * tan]),
    );
    let svg = svg("fig8.svg", (1200, 520), |root| -> Drawn {
        let (title, body) = root.split_vertically(36);
        title.titled(
            "Exp. 2 TCP paths on two sections of the cone (apex = target)",
            ("sans-serif", 18),
        )?;
        let panels = body.split_evenly((1, 2));
        for (k, (panel, name)) in panels
            .iter()
            .zip([
                "offset along e1 = a x z (m)",
                "offset along e2 = a x e1 (m)",
            ])
            .enumerate()
        {
            let mut ch = ChartBuilder::on(panel)
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(s_range.clone(), lateral.clone())?;
            ch.configure_mesh()
                .x_desc("distance along the cone axis from the start (m)")
                .y_desc(name)
                .draw()?;
            let cone = vec![(0.0, len * tan), (len, 0.0), (0.0, -len * tan)];
            ch.draw_series(std::iter::once(PathElement::new(
                cone,
                BLACK.stroke_width(2),
            )))?
            .label(format!("cone, phi = {} deg", g.cone_half_angle_deg))
            .legend(sample(BLACK.stroke_width(2)));
            ch.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (len, 0.0)],
                BLACK.mix(0.3).stroke_width(1),
            )))?;
            for scheme in &order {
                let c = scheme_color(scheme);
                let mut first = true;
                for (_, pts) in trials.iter().filter(|((s, _, _), _)| s == scheme) {
                    let line = pts.iter().map(|t| (t.0, if k == 0 { t.1 } else { t.2 }));
                    let series = ch.draw_series(LineSeries::new(line, c.stroke_width(2)))?;
                    if first {
                        series
                            .label(scheme_label(scheme))
                            .legend(sample(c.stroke_width(2)));
                        first = false;
                    }
                }
            }
            ch.draw_series([
                Circle::new((0.0, 0.0), 5, BLACK.filled()),
                Circle::new((len, 0.0), 7, RGBColor(214, 39, 40).stroke_width(2)),
            ])?;
            ch.draw_series(std::iter::once(Text::new(
                "start",
                (0.0, len * tan * 0.1),
                ("sans-serif", 14),
            )))?;
            ch.draw_series(std::iter::once(Text::new(
                "target",
                (len * 0.92, len * tan * 0.1),
                ("sans-serif", 14),
            )))?;
            legend(&mut ch, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })?;
    let per_scheme = trials.len() / order.len().max(1);
    Ok(Figure {
        file: "fig8.svg".into(),
        title: "Experiment 2: TCP paths and the cone".into(),
        svg,
        caption: format!(
            "{} paths ({} per scheme; trial 0 of the first subjects), sampled every 20 ms, projected on the two planes through the cone axis a (start to target): left e1 = a x z, right e2 = a x e1. Black: the cone boundary in that plane. The paper's Fig. 9(b) shows one such section for one trial per scheme.",
            trials.len(),
            per_scheme
        ),
    })
}
