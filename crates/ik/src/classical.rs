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
    /// Time the projector's solve on its own ([`Classical::timing_solves`]).
    time_solve: bool,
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
            time_solve: false,
        }
    }

    /// The same back-end timing its solve on its own (`StepDiagnostics::solve_time`; two clock
    /// reads, about 45 ns here): instrumentation, off in the control loop, which times the
    /// whole step either way.
    pub fn timing_solves(mut self, on: bool) -> Self {
        self.time_solve = on;
        self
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
        let t0 = self.time_solve.then(Instant::now);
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
    fn lambda_grows_quadratically_below_the_manipulability_threshold() {
        // Nakamura & Hanafusa: lambda^2 = lambda_0^2 (1 - w / w0)^2 for w < w0, else 0.
        let s = IkSettings {
            manipulability_threshold: 0.04,
            pinv_lambda_max: 0.1,
            ..IkSettings::default()
        };
        assert_eq!(pinv_lambda_sq(&s, 0.05), 0.0);
        assert_eq!(pinv_lambda_sq(&s, 0.04), 0.0);
        assert!((pinv_lambda_sq(&s, 0.0) - 0.01).abs() < 1e-15);
        assert!((pinv_lambda_sq(&s, 0.01) - 0.01 * 0.75 * 0.75).abs() < 1e-15);
        assert!((pinv_lambda_sq(&s, 0.03) - 0.01 * 0.25 * 0.25).abs() < 1e-15);
        let off = IkSettings {
            manipulability_threshold: 0.0,
            ..s
        };
        assert_eq!(pinv_lambda_sq(&off, 0.0), 0.0);
    }

    /// The SVD pseudo-inverse (nalgebra), the reference away from singularities.
    fn svd_pinv(j: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
        j.clone().pseudo_inverse(1e-12).unwrap()
    }

    /// A fixed-size matrix as a dynamic one (nalgebra's SVD pseudo-inverse needs one).
    fn dynm<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_column_slice(R, C, m.as_slice())
    }

    #[test]
    fn damped_pinv_is_the_pseudo_inverse_away_from_singularities() {
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(
            &Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]),
            &mut kin,
        );
        let (jp, l2) = damped_pinv(&IkSettings::default(), &kin.jacobian).unwrap();
        assert_eq!(l2, 0.0);
        assert!((dynm(&jp) - svd_pinv(&dynm(&kin.jacobian))).amax() < 1e-10);
        // Rank-deficient with no damping configured: the least damping that keeps it finite.
        let s = IkSettings {
            pinv_lambda_max: 0.0,
            ..IkSettings::default()
        };
        let mut j = kin.jacobian;
        let row4 = j.row(4).into_owned();
        j.set_row(5, &row4);
        let (jp, l2) = damped_pinv(&s, &j).unwrap();
        assert_eq!(l2, 1e-12);
        assert!(jp.iter().all(|v| v.is_finite()));
        // With damping: J' (J J' + l^2 I)^-1.
        let (jp, l2) = damped_pinv(&IkSettings::default(), &j).unwrap();
        assert_eq!(l2, 0.05 * 0.05);
        let want = j.transpose()
            * (j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * l2)
                .try_inverse()
                .unwrap();
        assert!((jp - want).amax() < 1e-9 * want.amax());
    }

    #[test]
    fn qdot_is_the_task_part_plus_the_null_space_projection_of_zeta() {
        // eq. (7): qdot = J^+ xdot_vf + (I - pinv(J'_m) J'_m) zeta, against SVD pseudo-inverses.
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(
            &Q7::from_column_slice(&[-0.4, 0.9, 0.5, -1.1, -0.6, 0.5, 0.3]),
            &mut kin,
        );
        let r = ivf_kinematics::so3::exp(&nalgebra::Vector3::new(-0.2, 0.6, 0.1));
        let jm = ivf_kinematics::express_in(&r, &kin.jacobian);
        let x = SVector::<f64, 6>::from_column_slice(&[0.02, 0.01, -0.03, 0.05, -0.1, 0.2]);
        let zeta = Q7::from_column_slice(&[0.3, -0.1, 0.2, 0.05, -0.25, 0.15, 0.1]);
        let s = IkSettings::default();
        let (qd, _) = classical_qdot(&s, &kin.jacobian, &jm, &x, &zeta).unwrap();
        let jm4 = SMatrix::<f64, 4, 7>::from_rows(&[jm.row(0), jm.row(3), jm.row(4), jm.row(5)]);
        let jm4 = dynm(&jm4);
        let n = nalgebra::DMatrix::<f64>::identity(7, 7) - svd_pinv(&jm4) * &jm4;
        let want = svd_pinv(&dynm(&kin.jacobian)) * dynm(&x) + n * dynm(&zeta);
        let err = (dynm(&qd) - want).amax();
        assert!(err < 1e-9, "{err}");
    }

    /// A target 0.27 m from the TCP at `q` and turned 0.54 rad from its orientation.
    fn target_near(q: &Q7) -> ivf_guidance::Target {
        let robot = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(q, &mut kin);
        ivf_guidance::Target {
            position: kin.tcp.translation + nalgebra::Vector3::new(0.2, -0.1, -0.15),
            rotation: ivf_kinematics::so3::exp(&nalgebra::Vector3::new(0.3, 0.4, -0.2))
                * kin.tcp.rotation,
        }
    }

    #[test]
    fn the_back_end_step_is_eq_7_with_the_beta_term_and_the_joint_bounds() {
        use crate::test_state::with_step_input;
        let q = Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]);
        let (f, tau) = (
            nalgebra::Vector3::new(3.0, -1.0, -2.0),
            nalgebra::Vector3::new(0.0, 0.1, 0.0),
        );
        let settings = BackendSettings::default();
        let qd = with_step_input(&q, target_near(&q), f, tau, |robot, kin, input| {
            let mut backend = Classical::new(robot, settings.clone());
            assert_eq!(backend.name(), "classical");
            let o = backend.step(input);
            assert!(backend.last_problem().is_none());
            assert_eq!(o.diagnostics.status, QpStatus::Solved);
            // The same from the parts: the beta term, the task rows, eq. (7), the limits.
            let term = crate::beta_term::evaluate(&settings, robot, input, &mut kin.clone());
            assert_eq!(term.state, BetaTermState::Active);
            let mut rows = TaskRows::zeros();
            rows.update(&settings.beta, input.guidance, kin, term.weight);
            let (qd, _) = classical_qdot(
                &settings.ik,
                &kin.jacobian,
                &rows.jm,
                &input.guidance.xdot_vf(),
                &term.grad,
            )
            .unwrap();
            let (want, _) = safety::limit_velocity(robot, qd);
            assert!((o.qdot - want).amax() < 1e-15, "{}", (o.qdot - want).amax());
            assert!(o.qdot.amax() > 0.0);
            qd
        });
        // Joint limits on, joint 3 just below its upper limit moving up: one period ends on it.
        let robot = kuka_lbr_med7_r800();
        let mut q_edge = q;
        let up = if qd[3] > 0.0 { 1.0 } else { -1.0 };
        q_edge[3] = if up > 0.0 {
            robot.upper()[3] - 1e-6
        } else {
            robot.lower()[3] + 1e-6
        };
        let mut limited = settings.clone();
        limited.ik.joint_limits = true;
        let (free, bounded) =
            with_step_input(&q_edge, target_near(&q_edge), f, tau, |r, _, input| {
                (
                    Classical::new(r, settings.clone()).step(input).qdot,
                    Classical::new(r, limited.clone()).step(input).qdot,
                )
            });
        let period = limited.control_loop.period;
        if free[3] * up > 1e-6 / period {
            assert!(bounded.amax() < free.amax());
            let next = q_edge[3] + bounded[3] * period;
            assert!(next <= robot.upper()[3] + 1e-12 && next >= robot.lower()[3] - 1e-12);
        }
        let (lb, ub) = crate::formulation::joint_velocity_bounds(&robot, &q_edge, period);
        assert!((0..7).all(|i| bounded[i] >= lb[i] - 1e-12 && bounded[i] <= ub[i] + 1e-12));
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
