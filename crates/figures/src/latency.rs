//! Step-latency percentile curves, HdrHistogram style: latency against `1/(1 - percentile)` on
//! log axes up to 99.999 %, one curve per back-end and option, the 1 ms control period marked.

use super::plot::{legend, palette, sample, svg, Drawn};
use super::Figure;
use ivf_results::Error;
use plotters::prelude::*;
use std::path::Path;

/// One `.hgrm` file: `(value us, percentile)` rows.
pub fn read_hgrm(path: &Path) -> Result<Vec<(f64, f64)>, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("cannot read {}: {e}", path.display())))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with("Value") {
            continue;
        }
        let mut f = t.split_whitespace();
        let parse = |s: Option<&str>| s.and_then(|x| x.parse::<f64>().ok());
        match (parse(f.next()), parse(f.next())) {
            (Some(v), Some(p))
                if v.is_finite()
                    && v.abs() <= super::figure_data::MAX_FIGURE_VALUE
                    && (0.0..=1.0).contains(&p) =>
            {
                out.push((v, p))
            }
            _ => {
                return Err(Error::input(format!(
                    "{}: line {} is not `value percentile ...`: {t:?}",
                    path.display(),
                    i + 1
                )))
            }
        }
    }
    if out.is_empty() {
        return Err(Error::input(format!(
            "{}: no percentile rows (expected ivf latency's .hgrm format)",
            path.display()
        )));
    }
    Ok(out)
}

/// Highest `1/(1-p)` drawn: 99.999 %.
const X_MAX: f64 = 1e5;

/// Draw `latency.svg` from named percentile distributions.
pub fn draw(curves: &[(String, Vec<(f64, f64)>)]) -> Result<Figure, Error> {
    let ymax = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .fold(1000.0f64, f64::max)
        * 1.5;
    let ymin = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .fold(f64::INFINITY, f64::min)
        .clamp(0.01, 1.0)
        / 1.5;
    let svg = svg("latency.svg", (1000, 560), |root| -> Drawn {
        let mut ch = ChartBuilder::on(root)
            .caption(
                "Control-step latency percentiles (ivf latency)",
                ("sans-serif", 18),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d((1f64..X_MAX).log_scale(), (ymin..ymax).log_scale())?;
        ch.configure_mesh()
            .x_desc("percentile, as 1/(1 - p): 10 = 90 %, 1000 = 99.9 %, 1e5 = 99.999 %")
            .y_desc("step latency (us)")
            .draw()?;
        for (i, (name, pts)) in curves.iter().enumerate() {
            let c = palette(i);
            let line = pts
                .iter()
                .filter(|(_, p)| *p < 1.0)
                .map(|(v, p)| (1.0 / (1.0 - p), *v))
                .filter(|(x, _)| *x <= X_MAX);
            ch.draw_series(LineSeries::new(line, c.stroke_width(2)))?
                .label(name.clone())
                .legend(sample(c.stroke_width(2)));
        }
        ch.draw_series(std::iter::once(PathElement::new(
            vec![(1.0, 1000.0), (X_MAX, 1000.0)],
            BLACK.stroke_width(2),
        )))?
        .label("1 ms control period")
        .legend(sample(BLACK.stroke_width(2)));
        legend(&mut ch, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })?;
    Ok(Figure {
        file: "latency.svg".into(),
        title: "Control-step latency".into(),
        svg,
        caption: format!(
            "{} distributions from ivf latency (.hgrm files). Wall-clock per step on this shared 2-core VM: the tail is the machine's as much as the code's.",
            curves.len()
        ),
    })
}
