//! Where the TCP went: how far it left the cone, and the rotation still to do when it arrived.

use crate::metrics::beta::APPROACH_EXCLUDE_M;
use ivf_guidance::{GuidanceFrame, Target};
use ivf_kinematics::{so3, Frame};

/// The largest distance outside the cone (eq. 1's radius at the TCP).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConeViolation {
    max_m: f64,
}

impl ConeViolation {
    /// The guidance frame at one step.
    pub fn push(&mut self, frame: &GuidanceFrame) {
        self.max_m = self.max_m.max(frame.dist_axis - frame.radius);
    }
    /// The largest distance outside (mm; 0 when never outside).
    pub fn max_mm(&self) -> f64 {
        self.max_m.max(0.0) * 1e3
    }
}

/// The true orientation error when the TCP first came within [`APPROACH_EXCLUDE_M`] of the
/// target: the rotation still to do on arrival, which the final error hides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrival {
    /// The error (deg; NaN until it arrived).
    pub orientation_error_deg: f64,
}

impl Default for Arrival {
    fn default() -> Self {
        Self {
            orientation_error_deg: f64::NAN,
        }
    }
}

impl Arrival {
    /// The TCP pose at one step.
    pub fn push(&mut self, tcp: &Frame, target: &Target) {
        if self.orientation_error_deg.is_nan()
            && (target.position - tcp.translation).norm() < APPROACH_EXCLUDE_M
        {
            self.orientation_error_deg =
                so3::angle_between(&tcp.rotation, &target.rotation).to_degrees();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn arrival_keeps_the_first_error_inside_the_zone() {
        let target = Target::from_rotation_vector(Vector3::zeros(), Vector3::zeros());
        let at = |x: f64, angle: f64| Frame {
            translation: Vector3::new(x, 0.0, 0.0),
            rotation: so3::exp(&Vector3::new(0.0, 0.0, angle)),
        };
        let mut a = Arrival::default();
        a.push(&at(0.01, 0.5), &target);
        assert!(a.orientation_error_deg.is_nan());
        a.push(&at(0.004, 0.1), &target);
        a.push(&at(0.001, 0.0), &target);
        assert!((a.orientation_error_deg - 0.1f64.to_degrees()).abs() < 1e-9);
    }
}
