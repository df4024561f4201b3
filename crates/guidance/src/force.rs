//! Force regulation by the cone, eq. (2)-(3): the gains `c_a`, `c_p` and the regulated force `f_r`.

use crate::cone::GuidanceFrame;
use crate::params::CpRule;
use nalgebra::Vector3;

/// The boundary-layer gain of eq. (3): 0 outside the cone, `((r - |e|)/eps)^2` in the layer of
/// width `eps` inside the boundary, 1 deeper inside, each only when `outward` (else 1).
/// Shared by `c_a`, `c_p` and the QP's `mu` (eq. 13).
#[inline]
pub fn boundary_gain(radius: f64, dist_axis: f64, eps: f64, outward: bool) -> f64 {
    if !outward {
        1.0
    } else if dist_axis >= radius {
        0.0
    } else if dist_axis >= radius - eps {
        let x = (radius - dist_axis) / eps;
        x * x
    } else {
        1.0
    }
}

/// Result of eq. (2)-(3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegulatedForce {
    /// Gain on the `delta` and `h` components, eq. (3).
    pub c_a: f64,
    /// Gain on the `eta_g` component.
    pub c_p: f64,
    /// `f_r = c_p (eta eta^T) f_u + c_a (delta delta^T + h h^T) f_u`, eq. (2).
    pub f_r: Vector3<f64>,
}

/// Regulate the operator's force `f_u` (base frame) by the cone.
#[inline]
pub fn regulate(
    frame: &GuidanceFrame,
    f_u: &Vector3<f64>,
    eps_r: f64,
    rule: CpRule,
) -> RegulatedForce {
    let (fe, fd, fh) = (frame.eta.dot(f_u), frame.delta.dot(f_u), frame.h.dot(f_u));
    // delta points to the axis, so f.delta < 0 pushes outward.
    let c_a = boundary_gain(frame.radius, frame.dist_axis, eps_r, fd < 0.0);
    let c_p = match rule {
        CpRule::Paper => boundary_gain(frame.radius, frame.dist_axis, eps_r, true),
        CpRule::Ungated => 1.0,
    };
    let f_r = frame.eta * (c_p * fe) + (frame.delta * fd + frame.h * fh) * c_a;
    RegulatedForce { c_a, c_p, f_r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_values_outside_in_the_layer_and_inside() {
        let (r, eps) = (0.05, 0.01);
        assert_eq!(boundary_gain(r, 0.07, eps, true), 0.0);
        assert_eq!(boundary_gain(r, r, eps, true), 0.0);
        assert!((boundary_gain(r, 0.048, eps, true) - 0.04).abs() < 1e-12);
        assert!((boundary_gain(r, 0.042, eps, true) - 0.64).abs() < 1e-12);
        assert_eq!(boundary_gain(r, 0.03, eps, true), 1.0);
        for d in [0.0, 0.045, 0.05, 0.07] {
            assert_eq!(boundary_gain(r, d, eps, false), 1.0);
        }
    }

    /// A guidance frame with axes x, y, z, `dist_axis` from the axis of a cone of radius 0.05.
    fn frame(dist_axis: f64) -> GuidanceFrame {
        GuidanceFrame {
            eta: Vector3::x(),
            delta: Vector3::y(),
            h: Vector3::z(),
            radius: 0.05,
            e: Vector3::y() * dist_axis,
            dist_axis,
            dist_target: 0.3,
        }
    }

    #[test]
    fn regulation_scales_the_cross_components_outward_and_the_axial_one_by_rule() {
        // eq. (2)-(3): f_r = c_p (eta eta') f_u + c_a (delta delta' + h h') f_u.
        let eps = 0.01;
        let f = frame(0.045); // gain 0.25 when moving outward
        let outward = Vector3::new(2.0, -3.0, 4.0); // f . delta < 0: away from the axis
        let r = regulate(&f, &outward, eps, CpRule::Paper);
        assert!((r.c_a - 0.25).abs() < 1e-12 && (r.c_p - 0.25).abs() < 1e-12);
        assert!((r.f_r - Vector3::new(0.5, -0.75, 1.0)).amax() < 1e-12);
        let r = regulate(&f, &outward, eps, CpRule::Ungated);
        assert!((r.c_a - 0.25).abs() < 1e-12 && r.c_p == 1.0);
        assert!((r.f_r - Vector3::new(2.0, -0.75, 1.0)).amax() < 1e-12);
        let inward = Vector3::new(2.0, 3.0, 4.0);
        let r = regulate(&f, &inward, eps, CpRule::Ungated);
        assert_eq!((r.c_a, r.c_p), (1.0, 1.0));
        assert!((r.f_r - inward).amax() < 1e-15);
        // Paper's c_p is gated regardless of the direction; outside the cone it is 0.
        let r = regulate(&frame(0.06), &inward, eps, CpRule::Paper);
        assert_eq!((r.c_a, r.c_p), (1.0, 0.0));
        assert!((r.f_r - Vector3::new(0.0, 3.0, 4.0)).amax() < 1e-15);
        let r = regulate(&frame(0.06), &outward, eps, CpRule::Paper);
        assert_eq!((r.c_a, r.c_p), (0.0, 0.0));
        assert_eq!(r.f_r, Vector3::zeros());
        // No component toward or away from the axis is not outward: c_a stays 1.
        let along = Vector3::new(2.0, 0.0, 4.0);
        let r = regulate(&f, &along, eps, CpRule::Ungated);
        assert_eq!(r.c_a, 1.0);
        assert_eq!(r.f_r, along);
    }

    #[test]
    fn gain_is_continuous_across_the_boundary_layer() {
        let (r, eps) = (0.05, 0.01);
        for &outward in &[true, false] {
            let mut prev = boundary_gain(r, 0.0, eps, outward);
            let n = 100_000;
            for k in 1..=n {
                let d = 0.07 * k as f64 / n as f64;
                let g = boundary_gain(r, d, eps, outward);
                assert!((g - prev).abs() < 1e-3, "jump at |e| = {d}: {prev} -> {g}");
                assert!((0.0..=1.0).contains(&g));
                prev = g;
            }
        }
        assert!((boundary_gain(r, 0.045, eps, true) - 0.25).abs() < 1e-12);
        assert_eq!(boundary_gain(r, 0.06, eps, false), 1.0);
    }
}
