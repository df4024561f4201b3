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
    #[error("{field}[{index}] = {value:.5e}: expected a finite number")]
    NotFinite {
        /// `P`, `q`, `A`, `l`, `u`, `lb` or `ub`.
        field: &'static str,
        /// Entry (row-major for matrices).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A lower bound exceeds its upper bound.
    #[error("{field} row {index}: lower {lower:.5e} > upper {upper:.5e}")]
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
        if self.plainly_valid() {
            return Ok(());
        }
        self.validate_exactly()
    }

    /// The check every solve starts with, without branches or dependent chains: finite `P`,
    /// `q`, `A` (exponent bits), ordered non-NaN bounds, exactly symmetric `P`. `false` sends
    /// the problem to [`Self::validate_exactly`], which names the offending value (or accepts an
    /// asymmetry within rounding).
    fn plainly_valid(&self) -> bool {
        const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
        // A value is non-finite iff its exponent field is all ones, iff adding 1 to that field
        // carries into the sign bit: adds and ORs, which vectorise (a 64-bit compare does not
        // on baseline x86-64). One fold per slice: a chained iterator here cost 50 ns a solve.
        let carry = |v: &[f64]| {
            v.iter()
                .fold(0u64, |m, x| m | ((x.to_bits() & EXPONENT) + (1 << 52)))
        };
        let nonfinite =
            (carry(self.p.as_slice()) | carry(self.q.as_slice()) | carry(self.a.as_slice())) >> 63;
        // `lo <= hi` is false for a NaN on either side.
        let mut ordered = true;
        for i in 0..M {
            ordered &= self.l[i] <= self.u[i];
        }
        for i in 0..N {
            ordered &= self.lb[i] <= self.ub[i];
        }
        let mut symmetric = true;
        for c in 0..N {
            for r in 0..c {
                symmetric &= self.p[(r, c)] == self.p[(c, r)];
            }
        }
        nonfinite == 0 && ordered && symmetric
    }

    /// [`Self::validate`] entry by entry, naming the first offending value.
    fn validate_exactly(&self) -> Result<(), ProblemError> {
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
        finite("P", self.p.as_slice(), N, N)?;
        finite("q", self.q.as_slice(), N, 1)?;
        finite("A", self.a.as_slice(), M, N)?;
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
        // Exactly symmetric P (every problem the pipeline builds) needs no scale.
        let mut asym = 0.0f64;
        for c in 0..N {
            for r in 0..c {
                asym = asym.max((self.p[(r, c)] - self.p[(c, r)]).abs());
            }
        }
        if asym > 0.0 {
            let big = self.p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            if asym > 1e-12 * big {
                return Err(ProblemError::NotSymmetric { asym });
            }
        }
        Ok(())
    }

    /// KKT residuals of `(x, y, z)` with `P x + q + A'y + z = 0` (OSQP's sign convention:
    /// `y_i > 0` at an upper bound, `< 0` at a lower one; `z` likewise for variable bounds).
    /// A non-finite entry in `x`, `y` or `z` gives infinite residuals: such a point is never
    /// "solved", however the arithmetic would round it.
    pub fn residuals(
        &self,
        x: &SVector<f64, N>,
        y: &SVector<f64, M>,
        z: &SVector<f64, N>,
    ) -> Residuals {
        let finite = |v: &[f64]| v.iter().all(|e| e.is_finite());
        if !(finite(x.as_slice()) && finite(y.as_slice()) && finite(z.as_slice())) {
            return Residuals {
                primal: f64::INFINITY,
                dual: f64::INFINITY,
                complementarity: f64::INFINITY,
            };
        }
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
        // Equalities (lo == hi) have no complementarity condition; a zero multiplier has none
        // either (and must not form 0 * inf at an infinite bound). A non-zero multiplier at an
        // infinite bound gives an infinite gap.
        let gap = |v: f64, mult: f64, lo: f64, hi: f64| {
            if lo == hi || mult == 0.0 {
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
        // Overflow (inf - inf) gives NaN, which f64::max would drop: report it as infinite.
        let nan_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        let ax_ok = finite(ax.as_slice());
        Residuals {
            primal: if ax_ok {
                nan_inf(primal.max(0.0))
            } else {
                f64::INFINITY
            },
            dual: nan_inf(dual),
            complementarity: if ax_ok { nan_inf(comp) } else { f64::INFINITY },
        }
    }

    /// qpsolvers' (and qpbenchmark's) duality gap of `(x, y, z)`:
    /// `|x'Px + q'x + sum_i (u_i y_i^+ + l_i y_i^-) + sum_j (ub_j z_j^+ + lb_j z_j^-)|`, the
    /// two-sided rows read as qpsolvers' `G x <= h` pair (an equality as `A x = b`). A zero
    /// multiplier at an infinite bound adds nothing; a non-zero one gives infinity.
    pub fn duality_gap(
        &self,
        x: &SVector<f64, N>,
        y: &SVector<f64, M>,
        z: &SVector<f64, N>,
    ) -> f64 {
        let term = |m: f64, lo: f64, hi: f64| {
            if m > 0.0 {
                m * hi
            } else if m < 0.0 {
                m * lo
            } else {
                0.0
            }
        };
        let mut g = x.dot(&(self.p * x)) + self.q.dot(x);
        for i in 0..M {
            g += term(y[i], self.l[i], self.u[i]);
        }
        for i in 0..N {
            g += term(z[i], self.lb[i], self.ub[i]);
        }
        if g.is_nan() {
            f64::INFINITY
        } else {
            g.abs()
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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    /// Forget every warm-start state (active set, iterates, factorisations), so that the next
    /// solve is the same as the first solve of a new solver.
    fn reset(&mut self);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector1, Vector2};

    /// `min 1/2 |x|^2 - x0  s.t.  x0 + x1 <= 1` (one row, no lower bound), `x0 >= 0`.
    fn one_row() -> QpProblem<2, 1> {
        let mut p = QpProblem::new(
            Matrix2::identity(),
            Vector2::new(-1.0, 0.0),
            SMatrix::<f64, 1, 2>::new(1.0, 1.0),
            Vector1::new(f64::NEG_INFINITY),
            Vector1::new(1.0),
        );
        p.lb = Vector2::new(0.0, f64::NEG_INFINITY);
        p
    }

    /// The branch-free check passes exactly the problems the entry-by-entry one accepts
    /// without rounding tolerance, and every rejection names the planted value: each entry of
    /// P, q, A set to NaN and to infinities, each bound to NaN, crossed bounds, asymmetry.
    #[test]
    fn fast_and_exact_validation_agree_entry_by_entry() {
        let base = one_row();
        assert!(base.plainly_valid() && base.validate_exactly().is_ok());
        let mut cases = Vec::new();
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..4 {
                let mut p = base.clone();
                p.p.as_mut_slice()[k] = v;
                cases.push(p);
            }
            for k in 0..2 {
                let mut p = base.clone();
                p.q[k] = v;
                cases.push(p);
                let mut p = base.clone();
                p.a[k] = v;
                cases.push(p);
            }
        }
        let mut p = base.clone();
        p.l[0] = f64::NAN;
        cases.push(p);
        let mut p = base.clone();
        p.ub[1] = f64::NAN;
        cases.push(p);
        let mut p = base.clone();
        p.lb[0] = 2.0;
        p.ub[0] = 1.0;
        cases.push(p);
        let mut p = base.clone();
        p.p[(0, 1)] = 1e-3;
        cases.push(p);
        for p in cases {
            assert!(!p.plainly_valid(), "{p:?}");
            assert!(p.validate().is_err(), "{p:?}");
        }
        // Asymmetry within rounding: not plainly valid, accepted by the exact check.
        let mut p = base.clone();
        p.p[(0, 1)] = 1e-15;
        assert!(!p.plainly_valid());
        assert!(p.validate().is_ok());
        // Infinite bounds are fine.
        assert!(base.lb[1] == f64::NEG_INFINITY && base.plainly_valid());
    }

    #[test]
    fn a_non_finite_point_has_infinite_residuals() {
        let p = one_row();
        let (y, z) = (Vector1::zeros(), Vector2::zeros());
        for bad in [f64::NAN, f64::INFINITY] {
            let r = p.residuals(&Vector2::new(bad, 0.0), &y, &z);
            assert!(
                r.primal.is_infinite() && r.dual.is_infinite(),
                "{bad}: {r:?}"
            );
            assert!(r.complementarity.is_infinite());
            let r = p.residuals(&Vector2::new(1.0, 0.0), &Vector1::new(bad), &z);
            assert!(r.dual.is_infinite(), "{bad}: {r:?}");
        }
    }

    #[test]
    fn duality_gap_vanishes_at_the_optimum_only() {
        // min 1/2 |x|^2 - x0 s.t. x0 + x1 <= 0.5: optimum (0.75, -0.25), y = 0.25 at the upper
        // side; P x + q + A'y = (0.75 - 1 + 0.25, -0.25 + 0.25) = 0.
        let mut p = one_row();
        p.u[0] = 0.5;
        p.lb = Vector2::from_element(f64::NEG_INFINITY);
        let (x, y, z) = (
            Vector2::new(0.75, -0.25),
            Vector1::new(0.25),
            Vector2::zeros(),
        );
        assert_eq!(p.residuals(&x, &y, &z).dual, 0.0);
        // x'Px + q'x + u y = 0.625 - 0.75 + 0.125 = 0.
        assert!(p.duality_gap(&x, &y, &z) < 1e-15);
        assert!((p.duality_gap(&x, &Vector1::new(0.5), &z) - 0.125).abs() < 1e-15);
        // A multiplier pointing at an infinite bound.
        assert!(p.duality_gap(&x, &Vector1::new(-0.5), &z).is_infinite());
    }

    #[test]
    fn zero_multiplier_at_an_infinite_bound_is_complementary() {
        let p = one_row();
        // The optimum (1, 0): the row is inactive, so y = 0 against l = -inf, and z = 0.
        let r = p.residuals(
            &Vector2::new(1.0, 0.0),
            &Vector1::zeros(),
            &Vector2::zeros(),
        );
        assert_eq!(r.complementarity, 0.0);
        assert_eq!(r.dual, 0.0);
        // A negative multiplier points at l = -inf: no bound to be active at.
        let r = p.residuals(
            &Vector2::new(1.0, 0.0),
            &Vector1::new(-0.5),
            &Vector2::zeros(),
        );
        assert!(r.complementarity.is_infinite(), "{r:?}");
    }
}
