//! What the operator spent: the TCP's path, the work done by the operator's wrench, and the
//! effort integrals of force and torque magnitude.

use nalgebra::Vector3;

/// Path length (m), energy (J) and effort (N s, N m s) summed over the steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Work {
    /// TCP path length (m).
    pub path_m: f64,
    /// Work done by the operator's wrench on the robot (J).
    pub energy_j: f64,
    /// Integral of the operator's force magnitude over time (N s). (ours)
    pub effort_force_ns: f64,
    /// Integral of the operator's torque magnitude over time (N m s). (ours)
    pub effort_torque_nms: f64,
}

impl Work {
    /// The operator's wrench `(f, tau)` held for `dt` (s).
    pub fn push_wrench(&mut self, f: &Vector3<f64>, tau: &Vector3<f64>, dt: f64) {
        self.effort_force_ns += f.norm() * dt;
        self.effort_torque_nms += tau.norm() * dt;
    }

    /// The TCP moved at `(v, w)` (m/s, rad/s) for `dt` under the wrench `(f, tau)`.
    pub fn push_motion(
        &mut self,
        (f, tau): (&Vector3<f64>, &Vector3<f64>),
        (v, w): (&Vector3<f64>, &Vector3<f64>),
        dt: f64,
    ) {
        self.path_m += v.norm() * dt;
        self.energy_j += (f.dot(v) + tau.dot(w)) * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_is_power_over_time_and_effort_ignores_motion() {
        let mut w = Work::default();
        let (f, tau) = (Vector3::new(3.0, 4.0, 0.0), Vector3::new(0.0, 0.0, 2.0));
        w.push_wrench(&f, &tau, 0.5);
        w.push_motion(
            (&f, &tau),
            (&Vector3::new(0.1, 0.0, 0.0), &Vector3::new(0.0, 0.0, -1.0)),
            0.5,
        );
        assert_eq!((w.effort_force_ns, w.effort_torque_nms), (2.5, 1.0));
        assert!((w.path_m - 0.05).abs() < 1e-15);
        // 0.3 W by the force, -2 W against the torque, for 0.5 s.
        assert!((w.energy_j - (-0.85)).abs() < 1e-15);
    }
}
