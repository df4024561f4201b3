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
