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
