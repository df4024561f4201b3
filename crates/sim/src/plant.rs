//! The simulated robot: kinematic, `q += qdot T` at the control period, the joint limits
//! enforced by clamping (as a position-controlled arm would hold a joint at its limit).

use ivf_kinematics::{KinematicsData, Robot7, Q7};
use nalgebra::{Vector3, Vector6};

/// One period of motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Joint positions after the period.
    pub q: Q7,
    /// Whether a joint limit clipped the update.
    pub clipped: bool,
    /// TCP linear velocity over the period actually moved (m/s, base frame).
    pub v: Vector3<f64>,
    /// TCP angular velocity over the period actually moved (rad/s, base frame).
    pub w: Vector3<f64>,
}

/// Integrate `qdot` over `dt` from `q`, whose FK and Jacobian are in `kin`; the TCP velocity is
/// the Jacobian at `q` times the joint motion actually made (after clamping).
pub fn integrate(robot: &Robot7, kin: &KinematicsData<7>, q: &Q7, qdot: &Q7, dt: f64) -> Motion {
    let mut qn = q + qdot * dt;
    let mut clipped = false;
    for i in 0..7 {
        let c = qn[i].clamp(robot.lower()[i], robot.upper()[i]);
        clipped |= c != qn[i];
        qn[i] = c;
    }
    let twist: Vector6<f64> = kin.jacobian * ((qn - q) / dt);
    Motion {
        q: qn,
        clipped,
        v: twist.fixed_rows::<3>(0).into_owned(),
        w: twist.fixed_rows::<3>(3).into_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;

    #[test]
    fn a_joint_at_its_limit_is_held_and_the_motion_is_what_was_made() {
        let robot = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&robot);
        let mut q = Q7::from_column_slice(&[0.1, 0.5, -0.2, -1.2, 0.3, 0.8, 0.1]);
        q[1] = robot.upper()[1] - 1e-4;
        robot.fk_jacobian(&q, &mut kin);
        let qdot = Q7::from_column_slice(&[0.2, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let m = integrate(&robot, &kin, &q, &qdot, 1e-3);
        assert!(m.clipped);
        assert_eq!(m.q[1], robot.upper()[1]);
        assert!((m.q[0] - (q[0] + 2e-4)).abs() < 1e-15);
        let made = (m.q - q) / 1e-3;
        let twist = kin.jacobian * made;
        assert_eq!(m.v, twist.fixed_rows::<3>(0).into_owned());
        assert!(
            (made[1] - 0.1).abs() < 1e-9,
            "joint 2 moved only to its limit"
        );
        let free = integrate(&robot, &kin, &q, &(qdot * 0.01), 1e-3);
        assert!(!free.clipped);
    }
}
