//! QP data, kept apart from solver state: `min 1/2 x'Px + q'x  s.t.  l <= Ax <= u,  lb <= x <= ub`.

use nalgebra::{SMatrix, SVector};
use std::time::Duration;

/// A dense QP with `N` variables and `M` two-sided rows. Infinite entries of `l`, `u`, `lb`, `ub`
/// mean "no bound"; `l_i == u_i` is an equality.
#[derive(Clone, Debug, PartialEq)]
pub struct QpProblem<const N: usize, const M: usize> {
    /// Symmetric cost matrix.
    pub p: SMatrix<f64, N, N>,
    /// Linear cost.
    pub q: SVector<f64, N>,
    /// Constraint rows.
    pub a: SMatrix<f64, M, N>,
    /// Row lower bounds.
    pub l: SVector<f64, M>,
    /// Row upper bounds.
    pub u: SVector<f64, M>,
    /// Variable lower bounds.
    pub lb: SVector<f64, N>,
    /// Variable upper bounds.
    pub ub: SVector<f64, N>,
}

/// Why a problem was rejected before solving.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// A matrix or vector entry is NaN or infinite where it must be finite.
    #[error("{field}[{index}] = {value}: expected a finite number")]
    NotFinite {
        /// `P`, `q`, `A`, `l`, `u`, `lb` or `ub`.
        field: &'static str,
        /// Entry (row-major for matrices).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A lower bound exceeds its upper bound.
    #[error("{field} row {index}: lower {lower} > upper {upper}")]
    BoundsCrossed {
        /// `l/u` or `lb/ub`.
        field: &'static str,
        /// Row.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// `P` is not symmetric.
    #[error("P is not symmetric: |P - P'| = {asym:.3e}")]
    NotSymmetric {
        /// Largest asymmetry.
        asym: f64,
    },
}

impl<const N: usize, const M: usize> QpProblem<N, M> {
    /// A problem with the given cost and rows, without variable bounds.
    pub fn new(
        p: SMatrix<f64, N, N>,
        q: SVector<f64, N>,
        a: SMatrix<f64, M, N>,
        l: SVector<f64, M>,
        u: SVector<f64, M>,
    ) -> Self {
        Self {
            p,
            q,
            a,
            l,
            u,
            lb: SVector::from_element(f64::NEG_INFINITY),
            ub: SVector::from_element(f64::INFINITY),
        }
    }

    /// Whether any variable bound is finite.
    pub fn has_bounds(&self) -> bool {
        self.lb.iter().chain(self.ub.iter()).any(|v| v.is_finite())
    }

    /// Check finiteness, bound order and symmetry.
    pub fn validate(&self) -> Result<(), ProblemError> {
        // Plain loops over the column-major storage: this runs before every solve.
        fn finite(
            field: &'static str,
            v: &[f64],
            rows: usize,
            cols: usize,
        ) -> Result<(), ProblemError> {
            for (k, &value) in v.iter().enumerate() {
                if !value.is_finite() {
                    // Report the row-major index.
                    let index = (k % rows) * cols + k / rows;
                    return Err(ProblemError::NotFinite {
                        field,
                        index,
                        value,
                    });
                }
            }
            Ok(())
        }
        // Fast path: a NaN or infinity anywhere makes the sum non-finite (the sum of finite
        // values overflows only near 1e308, and then the exact loops below decide).
        let sum: f64 = self
            .p
            .as_slice()
            .iter()
            .chain(self.q.as_slice())
            .chain(self.a.as_slice())
            .sum();
        if !sum.is_finite() {
            finite("P", self.p.as_slice(), N, N)?;
            finite("q", self.q.as_slice(), N, 1)?;
            finite("A", self.a.as_slice(), M, N)?;
        }
        fn not_nan(field: &'static str, v: &[f64]) -> Result<(), ProblemError> {
            match v.iter().position(|x| x.is_nan()) {
                Some(index) => Err(ProblemError::NotFinite {
                    field,
                    index,
                    value: f64::NAN,
                }),
                None => Ok(()),
            }
        }
        not_nan("l", self.l.as_slice())?;
        not_nan("u", self.u.as_slice())?;
        not_nan("lb", self.lb.as_slice())?;
        not_nan("ub", self.ub.as_slice())?;
        for i in 0..M {
            if self.l[i] > self.u[i] {
                return Err(ProblemError::BoundsCrossed {
                    field: "l/u",
                    index: i,
                    lower: self.l[i],
                    upper: self.u[i],
                });
            }
        }
        for i in 0..N {
            if self.lb[i] > self.ub[i] {
                return Err(ProblemError::BoundsCrossed {
                    field: "lb/ub",
                    index: i,
                    lower: self.lb[i],
                    upper: self.ub[i],
                });
            }
        }
        let (mut asym, mut big) = (0.0f64, 1.0f64);
        for c in 0..N {
            big = big.max(self.p[(c, c)].abs());
            for r in 0..c {
                asym = asym.max((self.p[(r, c)] - self.p[(c, r)]).abs());
                big = big.max(self.p[(r, c)].abs());
            }
        }
        if asym > 1e-12 * big {
            return Err(ProblemError::NotSymmetric { asym });
        }
        Ok(())
    }

    /// KKT residuals of `(x, y, z)` with `P x + q + A'y + z = 0` (OSQP's sign convention:
    /// `y_i > 0` at an upper bound, `< 0` at a lower one; `z` likewise for variable bounds).
    pub fn residuals(
        &self,
        x: &SVector<f64, N>,
        y: &SVector<f64, M>,
        z: &SVector<f64, N>,
    ) -> Residuals {
        let ax = self.a * x;
        let mut primal = 0.0f64;
        for i in 0..M {
            primal = primal.max(self.l[i] - ax[i]).max(ax[i] - self.u[i]);
        }
        for i in 0..N {
            primal = primal.max(self.lb[i] - x[i]).max(x[i] - self.ub[i]);
        }
        let dual = (self.p * x + self.q + self.a.transpose() * y + z).amax();
        // Complementarity: a multiplier may be non-zero only at the bound its sign points to.
        // Equalities (lo == hi) have no complementarity condition.
        let gap = |v: f64, mult: f64, lo: f64, hi: f64| {
            if lo == hi {
                0.0
            } else if mult > 0.0 {
                mult * (hi - v).abs()
            } else {
                -mult * (v - lo).abs()
            }
        };
        let mut comp = 0.0f64;
        for i in 0..M {
            comp = comp.max(gap(ax[i], y[i], self.l[i], self.u[i]));
        }
        for i in 0..N {
            comp = comp.max(gap(x[i], z[i], self.lb[i], self.ub[i]));
        }
        Residuals {
            primal: primal.max(0.0),
            dual,
            complementarity: comp,
        }
    }

    /// Objective value at `x`.
    pub fn objective(&self, x: &SVector<f64, N>) -> f64 {
        0.5 * x.dot(&(self.p * x)) + self.q.dot(x)
    }
}

/// KKT residuals (infinity norms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Residuals {
    /// Largest constraint violation.
    pub primal: f64,
    /// `|P x + q + A'y + z|`.
    pub dual: f64,
    /// Largest `|multiplier| * distance to its bound`.
    pub complementarity: f64,
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum QpStatus {
    /// Solved to the solver's tolerances.
    Solved,
    /// Solved to reduced accuracy (OSQP, Clarabel): not trusted as "solved".
    SolvedInaccurate,
    /// The constraints admit no point.
    PrimalInfeasible,
    /// The cost is unbounded below on the feasible set.
    DualInfeasible,
    /// `P` is not positive definite (our dense solver needs it strictly convex).
    NonConvex,
    /// Iteration limit reached.
    MaxIterations,
    /// The input failed validation.
    InvalidInput,
    /// The solver failed numerically.
    NumericalError,
}

impl QpStatus {
    /// Whether the solution can be used.
    pub fn is_solved(&self) -> bool {
        matches!(self, QpStatus::Solved)
    }

    /// Short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            QpStatus::Solved => "solved",
            QpStatus::SolvedInaccurate => "solved_inaccurate",
            QpStatus::PrimalInfeasible => "primal_infeasible",
            QpStatus::DualInfeasible => "dual_infeasible",
            QpStatus::NonConvex => "non_convex",
            QpStatus::MaxIterations => "max_iterations",
            QpStatus::InvalidInput => "invalid_input",
            QpStatus::NumericalError => "numerical_error",
        }
    }
}

/// A solver's answer: status, primal and dual solution, effort and residuals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSolution<const N: usize, const M: usize> {
    /// How the solve ended.
    pub status: QpStatus,
    /// Primal solution (zeros unless solved).
    pub x: SVector<f64, N>,
    /// Row multipliers (OSQP convention).
    pub y: SVector<f64, M>,
    /// Variable-bound multipliers (same convention).
    pub z: SVector<f64, N>,
    /// Iterations (active-set changes, IPM or ADMM iterations).
    pub iterations: u32,
    /// Wall time of the solve, set-up excluded where the solver separates it.
    pub solve_time: Duration,
    /// KKT residuals of the returned point.
    pub residuals: Residuals,
}

impl<const N: usize, const M: usize> QpSolution<N, M> {
    /// A failed solve with zero vectors.
    pub fn failed(status: QpStatus, iterations: u32, solve_time: Duration) -> Self {
        Self {
            status,
            x: SVector::zeros(),
            y: SVector::zeros(),
            z: SVector::zeros(),
            iterations,
            solve_time,
            residuals: Residuals::default(),
        }
    }
}

/// One interface for every QP solver: problem data in, solution out; the solver keeps whatever
/// state it needs between calls (factorisations, warm starts).
pub trait QpSolver<const N: usize, const M: usize> {
    /// Short name (e.g. `dense`, `clarabel`, `osqp`).
    fn name(&self) -> &'static str;
    /// Solve `problem`, reusing state from earlier calls where possible.
    fn solve(&mut self, problem: &QpProblem<N, M>) -> QpSolution<N, M>;
}
