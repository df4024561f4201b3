//! The paper's Fig. 9(a): beta along normalised progress toward the target per scheme (median
//! over trials and IQR band), and the distribution of beta over the approach per scheme, with
//! the paper's I-VF figure (88.1 +- 2.96 deg over the last 10 %) as a reference mark.

use super::fig7::{box_panel, TrialRow};
use super::figure_data::ProfileRow;
use super::plot::{five_numbers, legend, sample, scheme_color, scheme_label, svg, Drawn};
use super::Figure;
use ivf_results::Error;
use plotters::prelude::*;
use std::collections::BTreeMap;

/// The paper's I-VF beta over the last 10 % of the path: mean and sd (deg).
pub const PAPER_IVF_BETA: (f64, f64) = (88.1, 2.96);

/// One bin of a band: `(progress mid, q1, median, q3)`.
pub type Band = (f64, f64, f64, f64);

/// Per scheme and bin: `(progress mid, q1, median, q3)` over trials, bins without data left out.
pub fn bands(profiles: &[ProfileRow]) -> Vec<(String, Vec<Band>)> {
    let mut order: Vec<String> = Vec::new();
    let mut bins: BTreeMap<(String, u64), (f64, Vec<f64>)> = BTreeMap::new();
    for p in profiles {
        if !order.contains(&p.scheme) {
            order.push(p.scheme.clone());
        }
        let mid = 0.5 * (p.progress_lo + p.progress_hi);
        let e = bins
            .entry((p.scheme.clone(), (mid * 1e6) as u64))
            .or_insert((mid, Vec::new()));
        if let Some(b) = p.beta_deg {
            e.1.push(b);
        }
    }
    order
        .into_iter()
        .map(|s| {
            let pts = bins
                .iter()
                .filter(|((sc, _), _)| *sc == s)
                .filter_map(|(_, (mid, v))| five_numbers(v).map(|b| (*mid, b[1], b[2], b[3])))
                .collect();
            (s, pts)
        })
        .collect()
}

/// Draw `fig9.svg` from the profiles and the trial rows of experiment 2.
pub fn draw(profiles: &[ProfileRow], rows: &[TrialRow]) -> Result<Figure, Error> {
    let bands = bands(profiles);
    let ivf_index = super::fig7::schemes(rows).iter().position(|s| s == "ivf");
    let svg = svg("fig9.svg", (1200, 480), |root| -> Drawn {
        let (title, body) = root.split_vertically(36);
        title.titled(
            "Fig. 9(a) (exp2): beta along the progress toward the target, and over the approach",
            ("sans-serif", 18),
        )?;
        let (left, right) = body.split_horizontally(720);
        let mut ch = ChartBuilder::on(&left)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..1f64, 0f64..180f64)?;
        ch.configure_mesh()
            .x_desc("normalised progress 1 - d/d0")
            .y_desc("beta (deg)")
            .draw()?;
        for (scheme, pts) in &bands {
            let c = scheme_color(scheme);
            let mut poly: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            poly.extend(pts.iter().rev().map(|p| (p.0, p.3)));
            ch.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))?;
            ch.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.2)),
                c.stroke_width(3),
            ))?
            .label(format!("{} median, IQR band", scheme_label(scheme)))
            .legend(sample(c.stroke_width(3)));
        }
        let (m, sd) = PAPER_IVF_BETA;
        ch.draw_series([
            PathElement::new(vec![(0.9, m), (1.0, m)], BLACK.stroke_width(2)),
            PathElement::new(vec![(0.95, m - sd), (0.95, m + sd)], BLACK.stroke_width(2)),
        ])?
        .label("paper: I-VF 88.1 +- 2.96 deg, last 10 %")
        .legend(sample(BLACK.stroke_width(2)));
        legend(&mut ch, SeriesLabelPosition::LowerLeft)?;
        box_panel(
            &right,
            rows,
            |r| r.beta_approach_mean_deg,
            "beta over the approach (deg)",
            ivf_index.map(|i| (i, m, "paper: I-VF 88.1 deg".to_string())),
        )?;
        Ok(())
    })?;
    Ok(Figure {
        file: "fig9.svg".into(),
        title: "Fig. 9(a): beta by scheme".into(),
        svg,
        caption: "Left: per trial, the mean beta of the steps in each of 20 progress bins (the final 5 mm left out: there eta_g points anywhere); line: median over trials, band: IQR. Right: beta over the approach (progress 0.9-1, final 5 mm excluded, progress-weighted), one point per trial. Black: the paper's I-VF value (human subjects, real robot).".into(),
    })
}
