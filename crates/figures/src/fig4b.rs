//! The paper's Fig. 4(b): `omega_D` and `omega_nD` of eq. (4) against beta, for a push along
//! `eta_g` with a 1 N m torque perpendicular to it (c = 0.5, c_tau = 0.2, the paper's values),
//! computed by the guidance code itself (`ivf_guidance::admittance::split`).

use super::plot::{legend, sample, svg, Drawn};
use super::Figure;
use ivf_guidance::admittance;
use ivf_results::Error;
use nalgebra::Vector3;
use plotters::prelude::*;

/// The curves: `(beta_deg, |omega_D|, |omega_nD|)` for beta in [0, 180] deg.
pub fn curves() -> Vec<(f64, f64, f64)> {
    let (c, c_tau, theta) = (0.5, 0.2, 0.8);
    let eta = Vector3::x();
    (0..=180)
        .map(|k| {
            let b = (k as f64).to_radians();
            let u = Vector3::new(b.cos(), b.sin(), 0.0);
            // The torque: 1 N m, perpendicular to the force, as aligned with g as it can be
            // (at beta = 0 or 180 deg any perpendicular is; take +y).
            let perp = u - eta * u.dot(&eta);
            let tau = if perp.norm() > 1e-12 {
                perp.normalize()
            } else {
                Vector3::y()
            };
            let (wd, wnd) = admittance::split(&(u * theta), &tau, c, c_tau, 1e-3);
            (k as f64, wd.norm(), wnd.norm())
        })
        .collect()
}

/// Draw `fig4b.svg`.
pub fn draw() -> Result<Figure, Error> {
    let data = curves();
    let svg = svg("fig4b.svg", (720, 460), |root| -> Drawn {
        let mut ch = ChartBuilder::on(root)
            .caption(
                "Fig. 4(b): angular velocity split by beta (push along eta_g, 1 N m torque)",
                ("sans-serif", 18),
            )
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..180f64, 0f64..0.55f64)?;
        ch.configure_mesh()
            .x_desc("beta (deg)")
            .y_desc("angular velocity (rad/s)")
            .draw()?;
        let blue = RGBColor(31, 119, 180);
        let red = RGBColor(214, 39, 40);
        ch.draw_series(LineSeries::new(
            data.iter().map(|d| (d.0, d.1)),
            blue.stroke_width(3),
        ))?
        .label("omega_D = c [g] tau (preferred direction)")
        .legend(sample(blue.stroke_width(3)));
        ch.draw_series(LineSeries::new(
            data.iter().map(|d| (d.0, d.2)),
            red.stroke_width(3),
        ))?
        .label("omega_nD = c c_tau <g> tau (non-preferred)")
        .legend(sample(red.stroke_width(3)));
        ch.draw_series(std::iter::once(PathElement::new(
            vec![(90.0, 0.0), (90.0, 0.55)],
            BLACK.mix(0.4).stroke_width(1),
        )))?
        .label("beta = 90 deg (the paper's intuitive set-point)")
        .legend(sample(BLACK.mix(0.4)));
        legend(&mut ch, SeriesLabelPosition::LowerMiddle)?;
        Ok(())
    })?;
    Ok(Figure {
        file: "fig4b.svg".into(),
        title: "Fig. 4(b): omega_D and omega_nD against beta".into(),
        svg,
        caption: "From the guidance code (eq. 4) with c = 0.5, c_tau = 0.2 and |g| = 0.8 rad: \
                  omega_D = c sin(beta), omega_nD = c c_tau |cos(beta)|. The paper gives the \
                  curve, not values."
            .into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_are_the_closed_form() {
        for (b, wd, wnd) in curves() {
            let r = b.to_radians();
            assert!((wd - 0.5 * r.sin()).abs() < 1e-5, "{b}");
            assert!((wnd - 0.1 * r.cos().abs()).abs() < 1e-5, "{b}");
        }
    }
}
