//! What the operator spent: the TCP's path, the work done by the operator's wrench (in all and
//! by phase of the task), and the effort integrals of force and torque magnitude.

use nalgebra::Vector3;

/// The phase of the task a step's work is booked to, so that a difference in energy can be
/// traced to where it arises. (ours)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskPhase {
    /// Moving toward the target.
    Approach,
    /// The operator's gentle contact while the robot moves by itself (I-VF's strategy).
    Contact,
    /// Turning the tool at the target: the TCP within [`APPROACH_EXCLUDE_M`] of it, or an
    /// S-VF rotation.
    ///
    /// [`APPROACH_EXCLUDE_M`]: ivf_results::row::APPROACH_EXCLUDE_M
    InPlace,
}

/// Path length (m), energy (J) and effort (N s, N m s) summed over the steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Work {
    /// TCP path length (m).
    pub path_m: f64,
    /// The same path by [`TaskPhase`] (m; they sum to `path_m`).
    pub path_by_phase_m: [f64; 3],
    /// Work done by the operator's wrench on the robot (J).
    pub energy_j: f64,
    /// The same work by [`TaskPhase`]: approach, contact, in place (J; they sum to `energy_j`).
    pub energy_by_phase_j: [f64; 3],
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

    /// The TCP moved at `(v, w)` (m/s, rad/s) for `dt` under the wrench `(f, tau)`, in `phase`.
    pub fn push_motion(
        &mut self,
        (f, tau): (&Vector3<f64>, &Vector3<f64>),
        (v, w): (&Vector3<f64>, &Vector3<f64>),
        dt: f64,
        phase: TaskPhase,
    ) {
        self.path_m += v.norm() * dt;
        self.path_by_phase_m[phase as usize] += v.norm() * dt;
        let e = (f.dot(v) + tau.dot(w)) * dt;
        self.energy_j += e;
        self.energy_by_phase_j[phase as usize] += e;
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
            TaskPhase::Contact,
        );
        assert_eq!((w.effort_force_ns, w.effort_torque_nms), (2.5, 1.0));
        assert!((w.path_m - 0.05).abs() < 1e-15);
        // 0.3 W by the force, -2 W against the torque, for 0.5 s.
        assert!((w.energy_j - (-0.85)).abs() < 1e-15);
        assert_eq!(w.energy_by_phase_j, [0.0, w.energy_j, 0.0]);
        // Each phase's work goes to its own entry; the entries sum to the whole.
        w.push_motion(
            (&f, &tau),
            (&Vector3::x(), &Vector3::zeros()),
            0.1,
            TaskPhase::Approach,
        );
        w.push_motion(
            (&f, &tau),
            (&Vector3::y(), &Vector3::zeros()),
            0.1,
            TaskPhase::InPlace,
        );
        assert!((w.energy_by_phase_j[0] - 0.3).abs() < 1e-15);
        assert!((w.energy_by_phase_j[2] - 0.4).abs() < 1e-15);
        assert!((w.energy_by_phase_j.iter().sum::<f64>() - w.energy_j).abs() < 1e-15);
        assert_eq!(w.path_by_phase_m, [0.1, 0.05, 0.1]);
        assert!((w.path_by_phase_m.iter().sum::<f64>() - w.path_m).abs() < 1e-15);
    }
}
