//! I-VF IK back-ends: one control step turns the guidance output into joint velocities.
//!
//! Set up once ([`Backend::new`] from the robot, the settings and a [`BackendKind`]), then call
//! [`IkBackend::step`] every period with preallocated state; nothing allocates in the step
//! (for the dense QP solver; Clarabel and OSQP allocate inside their own libraries).
//!
//! Modules: [`settings`], [`beta_term`] (eq. 9, contact gate, sign rule), [`classical`] (eq. 7,
//! 10), [`formulation`] (eq. 12-16), [`safety`] (velocity limit on every output).

pub mod beta_term;
pub mod classical;
pub mod formulation;
pub mod safety;
pub mod scenario;
pub mod settings;

pub use beta_term::{BetaTerm, BetaTermState};
pub use formulation::{Convexification, TaskRows};
pub use settings::{BetaRule, IkSettings, MuRule, SettingsError};

use ivf_guidance::{GuidanceOutput, Target};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use ivf_qp::{
    ClarabelSettings, ClarabelSolver, DenseSolver, OsqpSettings, OsqpSolver, QpProblem, QpSolver,
    QpStatus,
};
use nalgebra::Vector3;
use std::time::{Duration, Instant};

/// What a back-end needs at one step.
#[derive(Clone, Copy, Debug)]
pub struct StepInput<'a> {
    /// Joint positions.
    pub q: &'a Q7,
    /// FK and Jacobian at `q`.
    pub kin: &'a KinematicsData<7>,
    /// The guidance layer's output at this pose and wrench.
    pub guidance: &'a GuidanceOutput,
    /// The target pose (for beta).
    pub target: &'a Target,
    /// Operator force (N, base frame).
    pub force: &'a Vector3<f64>,
    /// Operator torque (N m, base frame).
    pub torque: &'a Vector3<f64>,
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
    /// Solver status (`Solved` for the classical projector).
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
    /// Damping `lambda^2` of the classical pseudo-inverse (0 for the QP).
    pub damping: f64,
    /// Factor (<= 1) by which `qdot` was scaled to respect the joint velocity limits.
    pub velocity_scale: f64,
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
    /// The back-end's name (e.g. `qp-dense`).
    fn name(&self) -> &'static str;
    /// One control step.
    fn step(&mut self, input: &StepInput<'_>) -> StepOutput;
    /// The QP of the last step, for back-ends that build one.
    fn last_problem(&self) -> Option<&QpProblem<7, 6>>;
    /// Forget warm-start state (a new trial).
    fn reset(&mut self);
}

/// The available back-ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendKind {
    /// Classical null-space projector, eq. (7).
    Classical,
    /// I-VF QP with our dense Goldfarb-Idnani solver.
    QpDense,
    /// I-VF QP with Clarabel (qdldl).
    QpClarabel,
    /// I-VF QP with Clarabel and its faer linear solver.
    QpClarabelFaer,
    /// I-VF QP with OSQP (validation tolerances 1e-9).
    QpOsqp,
}

impl BackendKind {
    /// Every back-end: name, kind, one-line description.
    pub const ALL: [(&'static str, BackendKind, &'static str); 5] = [
        (
            "classical",
            BackendKind::Classical,
            "null-space projector: qdot = J+ xdot + (I - pinv(J'm) J'm) k grad beta (eq. 7)",
        ),
        (
            "qp-dense",
            BackendKind::QpDense,
            "I-VF QP (eq. 14-16), our dense Goldfarb-Idnani active-set solver, warm-started",
        ),
        (
            "qp-clarabel",
            BackendKind::QpClarabel,
            "I-VF QP with Clarabel (interior point, qdldl), data updated in place",
        ),
        (
            "qp-clarabel-faer",
            BackendKind::QpClarabelFaer,
            "I-VF QP with Clarabel and its faer linear solver (build with --features faer)",
        ),
        (
            "qp-osqp",
            BackendKind::QpOsqp,
            "I-VF QP with OSQP (ADMM, eps 1e-9, polished), updated and warm-started",
        ),
    ];

    /// Look a back-end up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .iter()
            .find(|(n, _, _)| *n == name)
            .map(|(_, k, _)| *k)
    }

    /// The back-end's name.
    pub fn name(&self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k, _)| k == self)
            .map(|(n, _, _)| *n)
            .unwrap_or("?")
    }

    /// Whether this build can run it.
    pub fn available(&self) -> bool {
        *self != BackendKind::QpClarabelFaer || cfg!(feature = "faer")
    }
}

/// The solver behind a QP back-end. The dense solver (the hot path) is kept inline.
#[allow(clippy::large_enum_variant)]
enum Solver {
    None,
    Dense(DenseSolver<7, 6>),
    Clarabel(Box<ClarabelSolver<7, 6>>),
    Osqp(Box<OsqpSolver<7, 6>>),
}

/// A back-end with its preallocated workspace (Model/Data split: the robot and settings are
/// fixed at set-up).
pub struct Backend {
    kind: BackendKind,
    robot: Robot7,
    settings: IkSettings,
    solver: Solver,
    scratch: KinematicsData<7>,
    qp: QpProblem<7, 6>,
    has_qp: bool,
}

/// A back-end could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// A setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// This build lacks the back-end.
    #[error("back-end {0} is not in this build (rebuild with --features faer)")]
    Unavailable(&'static str),
}

impl Backend {
    /// Set up a back-end.
    pub fn new(
        kind: BackendKind,
        robot: &Robot7,
        settings: IkSettings,
    ) -> Result<Self, BackendError> {
        settings.validate()?;
        if !kind.available() {
            return Err(BackendError::Unavailable(kind.name()));
        }
        let solver = match kind {
            BackendKind::Classical => Solver::None,
            BackendKind::QpDense => Solver::Dense(DenseSolver::default()),
            BackendKind::QpClarabel => {
                Solver::Clarabel(Box::new(ClarabelSolver::new(ClarabelSettings::default())))
            }
            BackendKind::QpClarabelFaer => {
                Solver::Clarabel(Box::new(ClarabelSolver::new(ClarabelSettings {
                    direct_solve_method: "faer",
                    ..Default::default()
                })))
            }
            BackendKind::QpOsqp => {
                Solver::Osqp(Box::new(OsqpSolver::new(OsqpSettings::validation())))
            }
        };
        let zero = QpProblem::new(
            nalgebra::SMatrix::identity(),
            Q7::zeros(),
            nalgebra::SMatrix::zeros(),
            nalgebra::Vector6::zeros(),
            nalgebra::Vector6::zeros(),
        );
        Ok(Self {
            kind,
            robot: robot.clone(),
            settings,
            solver,
            scratch: KinematicsData::new(robot),
            qp: zero,
            has_qp: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &IkSettings {
        &self.settings
    }
}

impl IkBackend for Backend {
    fn name(&self) -> &'static str {
        self.kind.name()
    }

    fn step(&mut self, input: &StepInput<'_>) -> StepOutput {
        let s = &self.settings;
        let contact = beta_term::in_contact(s, input.force, input.torque);
        let term = beta_term::evaluate(
            s,
            input.beta_enabled,
            &self.robot,
            input.q,
            input.kin,
            input.target,
            contact,
            &mut self.scratch,
        );
        let rows = TaskRows::new(
            s,
            input.guidance,
            input.kin,
            term.state == BetaTermState::Active,
        );
        let mut diag = StepDiagnostics {
            beta_before: term.beta,
            beta_term: term.state,
            status: QpStatus::Solved,
            iterations: 0,
            solve_time: Duration::ZERO,
            equality_residual: 0.0,
            bound_margin: 0.0,
            mu: rows.mu,
            convexification: Convexification::default(),
            damping: 0.0,
            velocity_scale: 1.0,
        };
        let raw = match &mut self.solver {
            Solver::None => {
                let t0 = Instant::now();
                let (qd, l2) = classical::classical_qdot(
                    s,
                    &input.kin.jacobian,
                    &rows.jm,
                    &input.guidance.xdot_vf(),
                    &term.grad,
                );
                diag.solve_time = t0.elapsed();
                diag.damping = l2;
                let qd = if s.joint_limits {
                    safety::fit_joint_bounds(&self.robot, input.q, s.period, &qd)
                } else {
                    qd
                };
                Some(qd)
            }
            solver => {
                diag.convexification =
                    formulation::build_qp(s, &self.robot, input.q, &rows, &term, &mut self.qp);
                self.has_qp = true;
                let sol = match solver {
                    Solver::Dense(d) => d.solve(&self.qp),
                    Solver::Clarabel(c) => c.solve(&self.qp),
                    Solver::Osqp(o) => o.solve(&self.qp),
                    Solver::None => unreachable!("handled above"),
                };
                diag.status = sol.status;
                diag.iterations = sol.iterations;
                diag.solve_time = sol.solve_time;
                sol.status.is_solved().then_some(sol.x)
            }
        };
        let (qdot, scale) = safety::limit_velocity(&self.robot, raw.unwrap_or_else(Q7::zeros));
        if raw.is_some() && !qdot.iter().all(|v| v.is_finite()) {
            diag.status = QpStatus::NumericalError;
        }
        diag.velocity_scale = scale;
        diag.equality_residual = rows.equality_residual(&qdot);
        diag.bound_margin = rows.bound_margin(&qdot);
        StepOutput {
            qdot,
            diagnostics: diag,
        }
    }

    fn last_problem(&self) -> Option<&QpProblem<7, 6>> {
        self.has_qp.then_some(&self.qp)
    }

    fn reset(&mut self) {
        if let Solver::Dense(d) = &mut self.solver {
            d.reset();
        }
    }
}
