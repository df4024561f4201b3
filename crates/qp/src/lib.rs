//! QP solvers behind one interface ([`QpSolver`]) for problems of the form
//! `min 1/2 x'Px + q'x  s.t.  l <= Ax <= u,  lb <= x <= ub`:
//! our dense Goldfarb-Idnani solver ([`dense`]), Clarabel ([`clarabel_qp`]) and OSQP ([`osqp_qp`]).
//!
//! Problem data ([`QpProblem`]) is kept apart from solver state; every solver returns a
//! [`QpSolution`] with status, iterations, solve time and KKT residuals.

pub mod clarabel_qp;
mod convex;
pub mod dense;
pub mod io;
pub mod npz;
pub mod osqp_qp;
mod problem;

pub use clarabel_qp::{ClarabelSettings, ClarabelSolver};
pub use dense::{DenseSettings, DenseSolver};
pub use osqp_qp::{OsqpSettings, OsqpSolver};
pub use problem::{ProblemError, QpProblem, QpSolution, QpSolver, QpStatus, Residuals};
