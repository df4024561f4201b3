//! Last line of defence on every back-end output: finite, and within the joint velocity limits.

use crate::formulation::joint_velocity_bounds;
use ivf_kinematics::{Robot7, Q7};

/// Scale `qdot` uniformly (direction kept) so that every joint is within its velocity limit;
/// non-finite input becomes zero. Returns the result and the scale applied.
pub fn limit_velocity(robot: &Robot7, qdot: Q7) -> (Q7, f64) {
    if !qdot.iter().all(|v| v.is_finite()) {
        return (Q7::zeros(), 0.0);
    }
    let vmax = robot.velocity_limits();
    let mut scale = 1.0f64;
    for i in 0..7 {
        if qdot[i].abs() > vmax[i] {
            scale = scale.min(vmax[i] / qdot[i].abs());
        }
    }
    (qdot * scale, scale)
}

/// Tolerance of [`within_velocity_limits`]: [`limit_velocity`]'s scaling may land a rounding
/// error above a limit.
pub const VELOCITY_LIMIT_TOLERANCE: f64 = 1e-9;

/// Whether `qdot` is finite and within the joint velocity limits (up to
/// [`VELOCITY_LIMIT_TOLERANCE`], relative): what [`limit_velocity`] guarantees and what the
/// controller checks again after the back-end.
pub fn within_velocity_limits(robot: &Robot7, qdot: &Q7) -> bool {
    let vmax = robot.velocity_limits();
    (0..7)
        .all(|i| qdot[i].is_finite() && qdot[i].abs() <= vmax[i] * (1.0 + VELOCITY_LIMIT_TOLERANCE))
}

/// For back-ends without inequality constraints: scale `qdot` uniformly so that one period
/// stays within the joint position and velocity bounds.
pub fn fit_joint_bounds(robot: &Robot7, q: &Q7, period: f64, qdot: &Q7) -> Q7 {
    let (lb, ub) = joint_velocity_bounds(robot, q, period);
    let mut scale = 1.0f64;
    for i in 0..7 {
        if qdot[i] > ub[i] {
            scale = scale.min((ub[i] / qdot[i]).max(0.0));
        } else if qdot[i] < lb[i] {
            scale = scale.min((lb[i] / qdot[i]).max(0.0));
        }
    }
    qdot * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;

    #[test]
    fn limit_velocity_scales_the_fastest_joint_onto_its_limit() {
        let robot = kuka_lbr_med7_r800();
        let vmax = *robot.velocity_limits();
        let slow = vmax * 0.5;
        assert_eq!(limit_velocity(&robot, slow), (slow, 1.0));
        // Joint 3 at twice its limit, joint 5 at -1.5 times: the larger ratio sets the scale.
        let mut fast = slow;
        fast[3] = 2.0 * vmax[3];
        fast[5] = -1.5 * vmax[5];
        let (out, scale) = limit_velocity(&robot, fast);
        assert_eq!(scale, 0.5);
        assert_eq!(out, fast * 0.5);
        assert!(within_velocity_limits(&robot, &out));
        let mut bad = slow;
        bad[2] = f64::NAN;
        assert_eq!(limit_velocity(&robot, bad), (Q7::zeros(), 0.0));
        bad[2] = f64::INFINITY;
        assert_eq!(limit_velocity(&robot, bad), (Q7::zeros(), 0.0));
    }

    #[test]
    fn within_velocity_limits_has_a_relative_tolerance_of_1e_9() {
        let robot = kuka_lbr_med7_r800();
        let vmax = *robot.velocity_limits();
        let at = |j: usize, v: f64| {
            let mut q = Q7::zeros();
            q[j] = v;
            within_velocity_limits(&robot, &q)
        };
        for j in 0..7 {
            assert!(at(j, vmax[j]) && at(j, -vmax[j]));
            assert!(at(j, vmax[j] * (1.0 + 0.5e-9)));
            assert!(!at(j, vmax[j] * (1.0 + 2e-9)) && !at(j, -vmax[j] * (1.0 + 2e-9)));
            assert!(!at(j, vmax[j] * 1.01));
            assert!(!at(j, f64::NAN) && !at(j, f64::INFINITY));
        }
        assert!(within_velocity_limits(&robot, &Q7::zeros()));
    }

    #[test]
    fn fit_joint_bounds_keeps_one_period_within_position_and_velocity_limits() {
        let robot = kuka_lbr_med7_r800();
        let vmax = *robot.velocity_limits();
        let (lo, hi) = (*robot.lower(), *robot.upper());
        let t = 1e-3;
        let mid = (lo + hi) * 0.5;
        let slow = vmax * 0.25;
        assert_eq!(fit_joint_bounds(&robot, &mid, t, &slow), slow);
        // Velocity-bound: joint 1 at 4x its limit (positive), joint 4 at -2x (negative).
        let mut fast = slow;
        fast[1] = 4.0 * vmax[1];
        assert_eq!(fit_joint_bounds(&robot, &mid, t, &fast), fast * 0.25);
        let mut back = slow;
        back[4] = -2.0 * vmax[4];
        assert_eq!(fit_joint_bounds(&robot, &mid, t, &back), back * 0.5);
        // Position-bound: joint 0 a tenth of a period's travel below its upper limit.
        let mut q = mid;
        q[0] = hi[0] - 0.1 * vmax[0] * t;
        let mut toward = Q7::zeros();
        toward[0] = vmax[0];
        let out = fit_joint_bounds(&robot, &q, t, &toward);
        assert!(
            (out[0] - 0.1 * vmax[0]).abs() < 1e-9 * vmax[0],
            "{}",
            out[0]
        );
        assert!(q[0] + out[0] * t <= hi[0] + 1e-12);
        // The same at the lower limit, moving down.
        q[0] = lo[0] + 0.2 * vmax[0] * t;
        let out = fit_joint_bounds(&robot, &q, t, &(-toward));
        assert!(
            (out[0] + 0.2 * vmax[0]).abs() < 1e-9 * vmax[0],
            "{}",
            out[0]
        );
        // Beyond the upper limit: no motion further out, full motion back.
        q[0] = hi[0] + 0.01;
        assert_eq!(fit_joint_bounds(&robot, &q, t, &toward), Q7::zeros());
        assert_eq!(fit_joint_bounds(&robot, &q, t, &(-toward)), -toward);
    }
}
