//! Fault injection for the stress test (feature `fault-injection`): a back-end wrapper that
//! corrupts every n-th output as a broken solver would, outside the production [`Workspace`]
//! and its step.
//!
//! [`Workspace`]: crate::Workspace

use ivf_ik::{IkBackend, StepInput, StepOutput};
use ivf_qp::QpProblem;
use std::cell::Cell;
use std::rc::Rc;

/// Wraps a back-end: every `every`-th step returns a non-finite `qdot` while claiming success;
/// the controller must hold the arm.
pub struct FaultInjector {
    inner: Box<dyn IkBackend>,
    every: u64,
    steps: u64,
    injected: Rc<Cell<u64>>,
}

impl FaultInjector {
    /// Wrap `inner`, corrupting every `every`-th step (0: never); `injected` counts the faults.
    pub fn new(inner: Box<dyn IkBackend>, every: u32, injected: Rc<Cell<u64>>) -> Self {
        Self {
            inner,
            every: u64::from(every),
            steps: 0,
            injected,
        }
    }
}

impl IkBackend for FaultInjector {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn step(&mut self, input: &StepInput<'_>) -> StepOutput {
        let mut out = self.inner.step(input);
        self.steps += 1;
        if self.every > 0 && self.steps.is_multiple_of(self.every) {
            out.qdot[0] = f64::NAN;
            self.injected.set(self.injected.get() + 1);
        }
        out
    }

    fn last_problem(&self) -> Option<&QpProblem<7, 6>> {
        self.inner.last_problem()
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}
