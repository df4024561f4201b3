//! The classical null-space projector, eq. (7), (9), (10):
//! `qdot = J^+ xdot_vf + N zeta`, `N = I - pinv(J'_m) J'_m`, `zeta = k grad beta`.

use crate::settings::{BackendSettings, IkSettings};
use crate::{
    finish, prepare, safety, BetaTerm, BetaTermState, IkBackend, StepDiagnostics, StepInput,
    StepOutput, TaskRows,
};
use ivf_kinematics::{KinematicsData, Robot7};
use ivf_qp::{QpProblem, QpStatus};
use nalgebra::{SMatrix, SVector};
use std::time::{Duration, Instant};

/// Damping `lambda^2` of a pseudo-inverse from the manipulability `w` (Nakamura & Hanafusa
/// 1986): 0 above `w0`, growing to `lambda_0^2` as `w -> 0`.
pub fn pinv_lambda_sq(settings: &IkSettings, w: f64) -> f64 {
    let w0 = settings.manipulability_threshold;
    if w >= w0 || w0 == 0.0 {
        0.0
    } else {
        let x = 1.0 - w / w0;
        settings.pinv_lambda_max * settings.pinv_lambda_max * x * x
    }
}

/// The damped pseudo-inverse could not be formed: `J J' + lambda^2 I` has no Cholesky factor
/// (a non-finite Jacobian).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("damped pseudo-inverse failed: J J' + {lambda_sq:e} I is not positive definite")]
pub struct PinvError {
    /// The damping that was tried.
    pub lambda_sq: f64,
}

/// Damped pseudo-inverse `J' (J J' + lambda^2 I)^{-1}` of an `R x 7` matrix, with `lambda`
/// from its manipulability `sqrt(det(J J'))`. Returns the inverse and `lambda^2`.
pub fn damped_pinv<const R: usize>(
    settings: &IkSettings,
    j: &SMatrix<f64, R, 7>,
) -> Result<(SMatrix<f64, 7, R>, f64), PinvError> {
    let jjt = j * j.transpose();
    // det(J J') from its Cholesky factor; a failed factorisation means rank deficient: w = 0.
    let w = jjt
        .cholesky()
        .map_or(0.0, |c| c.l().diagonal().iter().product::<f64>());
    let mut lambda_sq = pinv_lambda_sq(settings, w);
    // Rank-deficient with no damping configured: add the least damping that keeps it finite.
    if w == 0.0 && lambda_sq == 0.0 {
        lambda_sq = 1e-12;
    }
    let m = jjt + SMatrix::<f64, R, R>::identity() * lambda_sq;
    let inv = m.cholesky().ok_or(PinvError { lambda_sq })?.inverse();
    Ok((j.transpose() * inv, lambda_sq))
}

/// `qdot` of eq. (7) with `zeta` (already `k grad phi`), and `lambda^2` of `J^+`.
pub fn classical_qdot(
    settings: &IkSettings,
    j: &SMatrix<f64, 6, 7>,
    jm: &SMatrix<f64, 6, 7>,
    xdot_vf: &SVector<f64, 6>,
    zeta: &SVector<f64, 7>,
) -> Result<(SVector<f64, 7>, f64), PinvError> {
    let (jp, lambda_sq) = damped_pinv(settings, j)?;
    // J'_m: rows eta, omega_x', omega_y', omega_z' of J_m.
    let jm4 = SMatrix::<f64, 4, 7>::from_rows(&[jm.row(0), jm.row(3), jm.row(4), jm.row(5)]);
    let (jm4p, _) = damped_pinv(settings, &jm4)?;
    let n = SMatrix::<f64, 7, 7>::identity() - jm4p * jm4;
    Ok((jp * xdot_vf + n * zeta, lambda_sq))
}

/// The classical projector as a back-end. Without inequality constraints it meets the joint
/// limits (when on) by scaling `qdot` into the one-period bounds.
pub struct Classical {
    robot: Robot7,
    settings: BackendSettings,
    scratch: KinematicsData<7>,
    /// The beta term and task rows of the last step (written in place).
    term: BetaTerm,
    rows: TaskRows,
}

impl Classical {
    /// Set up for `robot` with validated `settings`.
    pub fn new(robot: &Robot7, settings: BackendSettings) -> Self {
        Self {
            robot: robot.clone(),
            scratch: KinematicsData::new(robot),
            term: BetaTerm::inactive(BetaTermState::Disabled, None),
            rows: TaskRows::zeros(),
            settings,
        }
    }
}

impl IkBackend for Classical {
    fn name(&self) -> &'static str {
        "classical"
    }

    fn step(&mut self, input: &StepInput<'_>) -> StepOutput {
        let s = &self.settings;
        let (term, rows) = (&mut self.term, &mut self.rows);
        prepare(s, &self.robot, input, &mut self.scratch, term, rows);
        let mut diag = StepDiagnostics::new(term, rows);
        let t0 = s.time_solve.then(Instant::now);
        let raw = classical_qdot(
            &s.ik,
            &input.pose.kin().jacobian,
            &rows.jm,
            &input.guidance.xdot_vf(),
            &term.grad,
        );
        diag.solve_time = t0.map_or(Duration::ZERO, |t| t.elapsed());
        let raw = match raw {
            Ok((qd, lambda_sq)) => {
                diag.pinv_lambda_sq = lambda_sq;
                Some(if s.ik.joint_limits {
                    safety::fit_joint_bounds(
                        &self.robot,
                        input.pose.q(),
                        s.control_loop.period,
                        &qd,
                    )
                } else {
                    qd
                })
            }
            Err(e) => {
                diag.pinv_lambda_sq = e.lambda_sq;
                diag.status = QpStatus::NumericalError;
                None
            }
        };
        finish(&self.robot, rows, raw, diag)
    }

    fn last_problem(&self) -> Option<&QpProblem<7, 6>> {
        None
    }

    /// The projector keeps no state between steps.
    fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Q7};

    #[test]
    fn null_space_motion_keeps_eta_and_rotation_rows() {
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(
            &Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]),
            &mut kin,
        );
        let r = ivf_kinematics::so3::exp(&nalgebra::Vector3::new(0.3, -0.2, 0.5));
        let jm = ivf_kinematics::express_in(&r, &kin.jacobian);
        let s = IkSettings::default();
        let zeta = Q7::from_fn(|i, _| 0.1 * (i as f64 - 3.0));
        let (qd, l2) = classical_qdot(&s, &kin.jacobian, &jm, &SVector::zeros(), &zeta).unwrap();
        assert_eq!(l2, 0.0);
        let t = jm * qd;
        for i in [0, 3, 4, 5] {
            assert!(t[i].abs() < 1e-12, "row {i}: {}", t[i]);
        }
        assert!(
            t[1].abs() + t[2].abs() > 1e-4,
            "null-space motion moves along delta/h"
        );
        // The task part tracks xdot_vf exactly away from singularities.
        let x = SVector::<f64, 6>::from_column_slice(&[0.01, -0.02, 0.03, 0.1, 0.0, -0.1]);
        let (qd, _) = classical_qdot(&s, &kin.jacobian, &jm, &x, &Q7::zeros()).unwrap();
        assert!((kin.jacobian * qd - x).amax() < 1e-12);
    }

    #[test]
    fn damping_bounds_qdot_at_a_singularity() {
        // At q = 0 the arm is stretched (rank 4); with damping the task part obeys
        // |J' (J J' + l^2 I)^-1 x| <= |x| / (2 l), and N = I - pinv(J'm) J'm has norm <= 1.
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q7::zeros(), &mut kin);
        let s = IkSettings::default();
        let x = SVector::<f64, 6>::from_column_slice(&[0.0, 0.3, 0.1, 0.2, 0.0, 0.0]);
        let zeta = Q7::from_element(0.1);
        let (qd, l2) = classical_qdot(&s, &kin.jacobian, &kin.jacobian, &x, &zeta).unwrap();
        assert!((l2 - s.pinv_lambda_max.powi(2)).abs() < 1e-12, "{l2}");
        let bound = x.norm() / (2.0 * l2.sqrt()) + zeta.norm();
        assert!(qd.norm() <= bound * (1.0 + 1e-9), "{} > {bound}", qd.norm());
    }

    #[test]
    fn a_failed_factorisation_is_reported() {
        let mut j = SMatrix::<f64, 6, 7>::identity();
        j[(2, 3)] = f64::NAN;
        let e = damped_pinv(&IkSettings::default(), &j).unwrap_err();
        assert!(e.lambda_sq > 0.0, "{e:?}");
        let s = IkSettings::default();
        assert!(classical_qdot(&s, &j, &j, &SVector::zeros(), &Q7::zeros()).is_err());
    }
}
