//! The damping ellipsoid, eq. (5): direction-dependent translational damping.

use crate::cone::GuidanceFrame;
use nalgebra::Vector3;

/// Damping `d` for a regulated force `f_r`: two half-ellipsoids in the guidance frame with
/// semi-axis `d_min` toward the target, `d_max` away from it and `d_mid` across it:
/// `1/d^2 = u_x^2/a_x^2 + (u_y^2 + u_z^2)/d_mid^2`, `u = f_r/|f_r|`, `u_x = u . eta_g`.
/// `f_r = 0` has no direction; it returns `d_mid` (ours), which multiplies a zero force.
#[inline]
pub fn ellipsoid_damping(
    frame: &GuidanceFrame,
    f_r: &Vector3<f64>,
    d_min: f64,
    d_mid: f64,
    d_max: f64,
) -> f64 {
    let n2 = f_r.norm_squared();
    if n2 == 0.0 {
        return d_mid;
    }
    let ux2 = frame.eta.dot(f_r).powi(2) / n2;
    let ax = if frame.eta.dot(f_r) >= 0.0 {
        d_min
    } else {
        d_max
    };
    let inv2 = ux2 / (ax * ax) + (1.0 - ux2).max(0.0) / (d_mid * d_mid);
    1.0 / inv2.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cone::Cone;

    #[test]
    fn damping_spans_min_mid_max() {
        let cone = Cone::new(&Vector3::zeros(), &Vector3::new(1.0, 0.0, 0.0), 0.3).unwrap();
        let f = GuidanceFrame::evaluate(&cone, &Vector3::new(0.0, 0.01, 0.0), None, 1e-4);
        let d = |v: Vector3<f64>| ellipsoid_damping(&f, &v, 100.0, 548.0, 3000.0);
        assert!((d(f.eta) - 100.0).abs() < 1e-9);
        assert!((d(-f.eta * 3.0) - 3000.0).abs() < 1e-9);
        assert!((d(f.delta) - 548.0).abs() < 1e-9);
        assert!(
            (d(f.h + f.eta) - 1.0 / (0.5f64 / 1e4 + 0.5 / 548.0f64.powi(2)).sqrt()).abs() < 1e-9
        );
        for k in 0..1000 {
            let a = k as f64 * 0.00628;
            let v = f.eta * a.cos() + f.delta * a.sin();
            assert!((100.0..=3000.0).contains(&d(v)));
        }
        assert_eq!(d(Vector3::zeros()), 548.0);
    }
}
