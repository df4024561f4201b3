//! Where the TCP went: how far it left the cone, and the rotation still to do on the way.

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

/// Normalised progress `1 - dist/dist0` at which the rotation still to do is measured. (ours)
pub const PROGRESS_MARKS: [f64; 2] = [0.5, 0.9];

/// The rotation still to do (the true orientation error) when the TCP first reached each of
/// [`PROGRESS_MARKS`]: how far the tool turned while it moved, defined for every scheme (S-VF's
/// is its initial rotation by construction: it translates first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationToDo {
    /// Distance to the target at the start (m).
    dist0: f64,
    /// The error at each mark (deg; NaN until the mark was reached).
    pub at_deg: [f64; 2],
}

impl RotationToDo {
    /// Start `dist0` (m) from the target.
    pub fn new(dist0: f64) -> Self {
        Self {
            dist0,
            at_deg: [f64::NAN; 2],
        }
    }

    /// The TCP pose at one step.
    pub fn push(&mut self, tcp: &Frame, target: &Target) {
        if !self.at_deg[1].is_nan() || self.dist0 <= 0.0 {
            return;
        }
        let progress = 1.0 - (target.position - tcp.translation).norm() / self.dist0;
        for (mark, at) in PROGRESS_MARKS.iter().zip(self.at_deg.iter_mut()) {
            if at.is_nan() && progress >= *mark {
                *at = so3::angle_between(&tcp.rotation, &target.rotation).to_degrees();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn the_rotation_to_do_is_read_when_each_mark_is_first_passed() {
        let target = Target::from_rotation_vector(Vector3::zeros(), Vector3::zeros());
        let at = |x: f64, angle: f64| Frame {
            translation: Vector3::new(x, 0.0, 0.0),
            rotation: so3::exp(&Vector3::new(0.0, 0.0, angle)),
        };
        let mut r = RotationToDo::new(0.1);
        r.push(&at(0.06, 0.5), &target);
        assert!(r.at_deg.iter().all(|a| a.is_nan()));
        // Progress 0.55 passes the first mark; 0.92 the second; later poses change nothing.
        r.push(&at(0.045, 0.4), &target);
        r.push(&at(0.03, 0.3), &target);
        r.push(&at(0.008, 0.2), &target);
        r.push(&at(0.0, 0.0), &target);
        assert!(
            (r.at_deg[0] - 0.4f64.to_degrees()).abs() < 1e-9,
            "{:?}",
            r.at_deg
        );
        assert!(
            (r.at_deg[1] - 0.2f64.to_degrees()).abs() < 1e-9,
            "{:?}",
            r.at_deg
        );
        // Both marks in one step.
        let mut r = RotationToDo::new(0.1);
        r.push(&at(0.001, 0.1), &target);
        assert_eq!(r.at_deg[0], r.at_deg[1]);
    }
}
