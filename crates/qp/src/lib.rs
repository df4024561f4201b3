//! QP solvers behind one interface ([`QpSolver`]) for problems of the form
//! `min 1/2 x'Px + q'x  s.t.  l <= Ax <= u,  lb <= x <= ub`:
//! our dense Goldfarb-Idnani dual active-set solver ([`goldfarb_idnani`]), Clarabel (feature
//! `clarabel`, on by default) and, with the `osqp` feature (its C sources build with cmake),
//! OSQP.
//!
//! Problem data ([`QpProblem`]) is kept apart from solver state; every solver returns a
//! [`QpSolution`] with status, iterations, solve time and KKT residuals. File formats (our JSON
//! schema and qpsolvers' `.npz`) are behind the `io` feature, so the solver core depends on
//! nalgebra and the solvers only.

#[cfg(feature = "clarabel")]
pub mod clarabel_qp;
#[cfg(any(feature = "clarabel", feature = "osqp"))]
mod convex;
pub mod goldfarb_idnani;
#[cfg(feature = "io")]
pub mod io;
pub mod kind;
#[cfg(feature = "io")]
pub mod npz;
#[cfg(feature = "osqp")]
pub mod osqp_qp;
mod problem;
pub mod settings;

#[cfg(feature = "clarabel")]
pub use clarabel_qp::ClarabelSolver;
pub use goldfarb_idnani::{GoldfarbIdnani, GoldfarbIdnaniSettings};
pub use kind::{SolverKind, UnknownSolver};
#[cfg(feature = "osqp")]
pub use osqp_qp::OsqpSolver;
pub use problem::{ProblemError, QpProblem, QpSolution, QpSolver, QpStatus, Residuals};
pub use settings::{ClarabelSettings, LinearSolver, OsqpSettings, UpdateMode};
