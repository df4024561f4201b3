//! The I-VF QP (eq. 12-16) as a back-end over any [`QpSolver`].

use crate::formulation::build_qp;
use crate::settings::BackendSettings;
use crate::{
    finish, prepare, BetaTerm, BetaTermState, IkBackend, StepDiagnostics, StepInput, StepOutput,
    TaskRows,
};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use ivf_qp::{QpProblem, QpSolver};
use nalgebra::{SMatrix, Vector6};

/// The I-VF QP solved by `S` each step. The QP lives in the back-end and is rewritten in place.
pub struct QpBackend<S> {
    robot: Robot7,
    settings: BackendSettings,
    solver: S,
    scratch: KinematicsData<7>,
    /// The beta term and task rows of the last step (written in place).
    term: BetaTerm,
    rows: TaskRows,
    /// The QP of the last step (`None` before the first).
    qp: Option<QpProblem<7, 6>>,
}

impl<S: QpSolver<7, 6>> QpBackend<S> {
    /// Set up for `robot` with validated `settings` and `solver`.
    pub fn new(robot: &Robot7, settings: BackendSettings, solver: S) -> Self {
        Self {
            robot: robot.clone(),
            settings,
            solver,
            scratch: KinematicsData::new(robot),
            term: BetaTerm::inactive(BetaTermState::Disabled, None),
            rows: TaskRows::zeros(),
            qp: None,
        }
    }

    /// The solver (for its counters and settings).
    pub fn solver(&self) -> &S {
        &self.solver
    }
}

impl<S: QpSolver<7, 6>> IkBackend for QpBackend<S> {
    fn name(&self) -> &'static str {
        self.solver.name()
    }

    fn step(&mut self, input: &StepInput<'_>) -> StepOutput {
        let s = &self.settings;
        let (term, rows) = (&mut self.term, &mut self.rows);
        prepare(s, &self.robot, input, &mut self.scratch, term, rows);
        let mut diag = StepDiagnostics::new(term, rows);
        let qp = self.qp.get_or_insert_with(|| {
            QpProblem::new(
                SMatrix::identity(),
                Q7::zeros(),
                SMatrix::zeros(),
                Vector6::zeros(),
                Vector6::zeros(),
            )
        });
        diag.convexification = build_qp(s, &self.robot, input.pose.q(), rows, term, qp);
        let sol = self.solver.solve(qp);
        diag.status = sol.status;
        diag.iterations = sol.iterations;
        diag.solve_time = sol.solve_time;
        finish(
            &self.robot,
            rows,
            sol.status.is_solved().then_some(sol.x),
            diag,
        )
    }

    fn last_problem(&self) -> Option<&QpProblem<7, 6>> {
        self.qp.as_ref()
    }

    fn reset(&mut self) {
        self.solver.reset();
        self.qp = None;
    }
}
