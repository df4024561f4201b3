//! Steps in which something other than the scheme shaped the motion: a solver that failed, a
//! refused or held step, an infeasible QP, a joint limit, the TCP speed limits.

use ivf_control::ControlOutput;
use ivf_qp::QpStatus;

/// Counts of control steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCounts {
    /// Steps whose solver did not return a solution, whose step was refused, or whose output
    /// the controller held (the robot did not move).
    pub solver_failures: u64,
    /// Steps whose QP was infeasible (the arm was held).
    pub infeasible: u64,
    /// Steps in which a joint limit clipped the update.
    pub joint_clipping: u64,
    /// Steps scaled down by the hand-guiding TCP speed limits.
    pub tcp_limited: u64,
}

impl StepCounts {
    /// A step the controller refused: nothing computed, no motion.
    pub fn push_refused(&mut self) {
        self.solver_failures += 1;
    }

    /// A step the controller computed.
    pub fn push_step(&mut self, step: &ControlOutput) {
        let status = step.diagnostics.status;
        self.solver_failures += (!status.is_solved() || step.safety.held) as u64;
        self.infeasible += (status == QpStatus::PrimalInfeasible) as u64;
        self.tcp_limited += (step.safety.tcp_speed_scale < 1.0) as u64;
    }

    /// Whether the plant clipped the step's motion at a joint limit.
    pub fn push_clipping(&mut self, clipped: bool) {
        self.joint_clipping += clipped as u64;
    }
}
