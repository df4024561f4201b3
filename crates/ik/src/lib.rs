//! I-VF IK back-ends: one control step turns the guidance output into joint velocities.
//!
//! A back-end is a type that implements [`IkBackend`]: the classical null-space projector
//! ([`Classical`], eq. 7 and 10) and the I-VF QP over any QP solver ([`QpBackend`], eq. 12-16).
//! Each is set up once from the robot and [`BackendSettings`] (loop period, [`IkSettings`],
//! [`BetaTermSettings`]); `step` then writes into preallocated
//! state (nothing allocates with our Goldfarb-Idnani solver; Clarabel and OSQP allocate inside
//! their own libraries). The controller (`ivf-control`) is the one place that builds their
//! [`StepInput`].
//!
//! Modules: [`settings`], [`beta_term`] (eq. 9, sign rule, fade), [`classical`] (eq. 7,
//! 10), [`formulation`] (eq. 12-16), [`qp_backend`], [`safety`] (velocity limit on every output).

pub mod beta_term;
pub mod classical;
pub mod eigen;
pub mod formulation;
pub mod qp_backend;
pub mod safety;
pub mod settings;

pub use beta_term::{BetaTerm, BetaTermState};
pub use classical::Classical;
pub use formulation::{Convexification, TaskRows};
pub use qp_backend::QpBackend;
pub use settings::{
    BackendSettings, BetaRule, BetaTermSettings, Hessian, IkSettings, LoopSettings, MuRule,
    SettingsError,
};

use ivf_guidance::{beta::PoseToTarget, GuidanceOutput};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use ivf_qp::{QpProblem, QpStatus};
use std::time::Duration;

/// What a back-end needs at one step. Built by the controller.
#[derive(Clone, Copy, Debug)]
pub struct StepInput<'a> {
    /// Joint positions, FK and Jacobian, and the SO(3) log toward the fixture's target: beta's
    /// pose (eq. 8), with the log the guidance's `g` came from.
    pub pose: &'a PoseToTarget<'a>,
    /// The guidance layer's output at this pose and wrench, after the scheme.
    pub guidance: &'a GuidanceOutput,
    /// Whether the operator touches the handle (the controller's contact gate): the beta term
    /// acts only then.
    pub in_contact: bool,
    /// Whether the scheme uses the beta term (`ivf`: yes; `vf`, `svf`, `adm`: no).
    pub beta_enabled: bool,
}

/// Diagnostics of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepDiagnostics {
    /// beta before the step (rad), where defined.
    pub beta_before: Option<f64>,
    /// Whether the beta term acted, and why not.
    pub beta_term: BetaTermState,
    /// Solver status (`Solved` for the classical projector unless its pseudo-inverse failed;
    /// `NumericalError` whenever the raw solution was not finite).
    pub status: QpStatus,
    /// Solver iterations (0 for the classical projector).
    pub iterations: u32,
    /// Solve time (formulation excluded) as the solver reports it.
    pub solve_time: Duration,
    /// Largest residual of the equality rows (eta, rotation) of `J_m qdot = xdot'`.
    pub equality_residual: f64,
    /// Smallest distance of the delta/h rows from their bounds (negative: outside).
    pub bound_margin: f64,
    /// `mu` of eq. (13).
    pub mu: f64,
    /// Convexification of `Q~`.
    pub convexification: Convexification,
    /// Damping `lambda^2` (rad^2-free, the same unit as `J J'`) of the classical damped
    /// pseudo-inverse (0 for the QP).
    pub pinv_lambda_sq: f64,
    /// Factor (<= 1) by which `qdot` was scaled to respect the joint velocity limits.
    pub velocity_scale: f64,
}

impl StepDiagnostics {
    /// Diagnostics before the back-end has solved anything.
    fn new(term: &BetaTerm, rows: &TaskRows) -> Self {
        Self {
            beta_before: term.beta,
            beta_term: term.state,
            status: QpStatus::Solved,
            iterations: 0,
            solve_time: Duration::ZERO,
            equality_residual: 0.0,
            bound_margin: 0.0,
            mu: rows.mu,
            convexification: Convexification::default(),
            pinv_lambda_sq: 0.0,
            velocity_scale: 1.0,
        }
    }
}

/// A back-end's answer: `qdot` (always finite and within the joint velocity limits; zero when the
/// solver failed) and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutput {
    /// Joint velocities (rad/s).
    pub qdot: Q7,
    /// Diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// An interchangeable IK back-end.
pub trait IkBackend {
    /// The solver behind it (e.g. `goldfarb-idnani`; `classical` for the projector).
    fn name(&self) -> &'static str;
    /// One control step.
    fn step(&mut self, input: &StepInput<'_>) -> StepOutput;
    /// The QP of the last step, for back-ends that build one.
    fn last_problem(&self) -> Option<&QpProblem<7, 6>>;
    /// Forget warm-start state (a new trial): the next step is the same as a fresh back-end's.
    fn reset(&mut self);
}

/// The shared tail of every back-end: a raw solution that is missing (solver failure) or not
/// finite becomes zero, a non-finite one is reported as a numerical error, and the rest is
/// scaled into the joint velocity limits; then the task residuals are measured.
fn finish(
    robot: &Robot7,
    rows: &TaskRows,
    raw: Option<Q7>,
    mut diag: StepDiagnostics,
) -> StepOutput {
    let raw = match raw {
        Some(q) if q.iter().all(|v| v.is_finite()) => Some(q),
        Some(_) => {
            diag.status = QpStatus::NumericalError;
            None
        }
        None => None,
    };
    let (qdot, scale) = match raw {
        Some(q) => safety::limit_velocity(robot, q),
        None => (Q7::zeros(), 0.0),
    };
    diag.velocity_scale = scale;
    diag.equality_residual = rows.equality_residual(&qdot);
    diag.bound_margin = rows.bound_margin(&qdot);
    StepOutput {
        qdot,
        diagnostics: diag,
    }
}

/// The beta term and the task rows of a step: what both back-ends compute first. Written into
/// the back-end's own `term` and `rows` (returning them moved about 0.9 kB through two `memcpy`
/// calls per step).
fn prepare(
    settings: &BackendSettings,
    robot: &Robot7,
    input: &StepInput<'_>,
    scratch: &mut KinematicsData<7>,
    term: &mut BetaTerm,
    rows: &mut TaskRows,
) {
    *term = beta_term::evaluate(settings, robot, input, scratch);
    rows.update(
        &settings.beta,
        input.guidance,
        input.pose.kin(),
        term.weight,
    );
}

/// Test support: the step input at a state.
#[cfg(test)]
pub(crate) mod test_state {
    use super::StepInput;
    use ivf_guidance::{beta::PoseToTarget, Guidance, GuidanceParams, GuidanceState, Target};
    use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Robot7, Q7};
    use nalgebra::Vector3;

    /// The KUKA arm at `q`, a fixture created at its TCP toward `target`, and the step input
    /// under the wrench `(f, tau)`, in contact and with the beta term enabled: `run` gets the
    /// robot, the kinematics at `q` and the input.
    pub fn with_step_input<R>(
        q: &Q7,
        target: Target,
        f: Vector3<f64>,
        tau: Vector3<f64>,
        run: impl FnOnce(&Robot7, &KinematicsData<7>, &StepInput<'_>) -> R,
    ) -> R {
        let robot = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(q, &mut kin);
        let g = Guidance::new(GuidanceParams::default(), &kin.tcp.translation, target).unwrap();
        let pose = PoseToTarget::new(q, &kin, &g.fixture.target);
        let out = g.evaluate_at(&mut GuidanceState::default(), &pose, &f, &tau);
        let input = StepInput {
            pose: &pose,
            guidance: &out,
            in_contact: true,
            beta_enabled: true,
        };
        run(&robot, &kin, &input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;

    fn rows() -> TaskRows {
        TaskRows {
            jm: nalgebra::SMatrix::identity(),
            xdot: nalgebra::Vector6::zeros(),
            mu: 1.0,
            lower: nalgebra::Vector6::zeros(),
            upper: nalgebra::Vector6::zeros(),
        }
    }

    fn diag() -> StepDiagnostics {
        StepDiagnostics::new(&BetaTerm::inactive(BetaTermState::Disabled, None), &rows())
    }

    #[test]
    fn a_non_finite_raw_solution_is_a_numerical_error() {
        let robot = kuka_lbr_med7_r800();
        let mut bad = Q7::from_element(0.1);
        bad[3] = f64::NAN;
        let o = finish(&robot, &rows(), Some(bad), diag());
        assert_eq!(o.diagnostics.status, QpStatus::NumericalError);
        assert_eq!(o.qdot, Q7::zeros());
        assert_eq!(o.diagnostics.velocity_scale, 0.0);
        bad[3] = f64::INFINITY;
        let o = finish(&robot, &rows(), Some(bad), diag());
        assert_eq!(o.diagnostics.status, QpStatus::NumericalError);
    }

    #[test]
    fn a_finite_raw_solution_keeps_its_status_and_is_scaled_into_the_limits() {
        let robot = kuka_lbr_med7_r800();
        let raw = Q7::from_element(10.0);
        let o = finish(&robot, &rows(), Some(raw), diag());
        assert_eq!(o.diagnostics.status, QpStatus::Solved);
        let vmax = robot.velocity_limits();
        let expected = (0..7).map(|i| vmax[i] / 10.0).fold(1.0, f64::min);
        assert!((o.diagnostics.velocity_scale - expected).abs() < 1e-15);
        assert!((o.qdot - raw * expected).amax() < 1e-12);
    }
}
