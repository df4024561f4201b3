//! Clarabel (interior point) behind [`QpSolver`].
//!
//! The dense pattern is kept with explicit zeros, so a new problem with the same row layout
//! (which rows are equalities, which sides are finite) updates the solver's data in place;
//! a changed layout rebuilds it. [`UpdateMode::Rebuild`] always rebuilds, for comparison.

use crate::convex::is_psd;
use crate::problem::{QpProblem, QpSolution, QpSolver, QpStatus};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::SVector;
use std::time::{Duration, Instant};

pub use crate::settings::{ClarabelSettings, LinearSolver, UpdateMode};

/// One row of Clarabel's `A x + s = b`: which candidate (rows, then bounds) and which side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RowKind {
    Equality(usize),
    Upper(usize),
    Lower(usize),
}

/// Clarabel with its persistent solver and data buffers.
pub struct ClarabelSolver<const N: usize, const M: usize> {
    /// Settings.
    pub settings: ClarabelSettings,
    layout: Vec<RowKind>,
    n_eq: usize,
    solver: Option<DefaultSolver<f64>>,
    p_vals: Vec<f64>,
    a_vals: Vec<f64>,
    b: Vec<f64>,
    /// Rebuilds and in-place updates so far.
    pub rebuilds: u64,
    /// In-place updates so far.
    pub updates: u64,
}

impl<const N: usize, const M: usize> ClarabelSolver<N, M> {
    /// A solver with `settings`; set up on the first solve.
    pub fn new(settings: ClarabelSettings) -> Self {
        Self {
            settings,
            layout: Vec::new(),
            n_eq: 0,
            solver: None,
            p_vals: Vec::new(),
            a_vals: Vec::new(),
            b: Vec::new(),
            rebuilds: 0,
            updates: 0,
        }
    }

    fn layout_of(p: &QpProblem<N, M>) -> Vec<RowKind> {
        let bounds = |i: usize| {
            if i < M {
                (p.l[i], p.u[i])
            } else {
                (p.lb[i - M], p.ub[i - M])
            }
        };
        let mut eq = Vec::new();
        let mut ineq = Vec::new();
        for i in 0..M + N {
            let (lo, hi) = bounds(i);
            if lo == hi {
                eq.push(RowKind::Equality(i));
            } else {
                if hi.is_finite() {
                    ineq.push(RowKind::Upper(i));
                }
                if lo.is_finite() {
                    ineq.push(RowKind::Lower(i));
                }
            }
        }
        eq.extend(ineq);
        eq
    }

    fn candidate(k: RowKind) -> usize {
        match k {
            RowKind::Equality(i) | RowKind::Upper(i) | RowKind::Lower(i) => i,
        }
    }

    /// Fill the value buffers (dense pattern, column-major) for `p`.
    fn fill(&mut self, p: &QpProblem<N, M>) {
        self.p_vals.clear();
        for j in 0..N {
            for i in 0..=j {
                self.p_vals.push(p.p[(i, j)]);
            }
        }
        self.a_vals.clear();
        for j in 0..N {
            for &k in &self.layout {
                let i = Self::candidate(k);
                let sign = if matches!(k, RowKind::Lower(_)) {
                    -1.0
                } else {
                    1.0
                };
                if i < M {
                    self.a_vals.push(sign * p.a[(i, j)]);
                } else if i - M == j {
                    self.a_vals.push(sign);
                }
            }
        }
        self.b.clear();
        for &k in &self.layout {
            let i = Self::candidate(k);
            let (lo, hi) = if i < M {
                (p.l[i], p.u[i])
            } else {
                (p.lb[i - M], p.ub[i - M])
            };
            self.b.push(match k {
                RowKind::Equality(_) => lo,
                RowKind::Upper(_) => hi,
                RowKind::Lower(_) => -lo,
            });
        }
    }

    fn patterns(&self) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..N {
            rowval.extend(0..=j);
            colptr.push(rowval.len());
        }
        let pm = CscMatrix::new(N, N, colptr, rowval, self.p_vals.clone());
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..N {
            for (r, &k) in self.layout.iter().enumerate() {
                let i = Self::candidate(k);
                if i < M || i - M == j {
                    rowval.push(r);
                }
            }
            colptr.push(rowval.len());
        }
        let am = CscMatrix::new(self.layout.len(), N, colptr, rowval, self.a_vals.clone());
        (pm, am)
    }

    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        let s = &self.settings;
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .direct_solve_method(s.linear_solver.name().to_string())
            .tol_gap_abs(s.tol)
            .tol_gap_rel(s.tol)
            .tol_feas(s.tol)
            .tol_ktratio(s.tol.sqrt())
            .max_iter(s.max_iter)
            .build()
            .expect("valid Clarabel settings")
    }
}

impl<const N: usize, const M: usize> QpSolver<N, M> for ClarabelSolver<N, M> {
    fn name(&self) -> &'static str {
        if self.settings.linear_solver == LinearSolver::Faer {
            "clarabel-faer"
        } else {
            "clarabel"
        }
    }

    /// Drop the Clarabel solver (its factorisation and iterates): the next solve rebuilds it.
    fn reset(&mut self) {
        self.solver = None;
        self.layout.clear();
    }

    fn solve(&mut self, problem: &QpProblem<N, M>) -> QpSolution<N, M> {
        let t0 = Instant::now();
        if problem.validate().is_err() {
            return QpSolution::failed(QpStatus::InvalidInput, 0, t0.elapsed());
        }
        if !is_psd(&problem.p) {
            return QpSolution::failed(QpStatus::NonConvex, 0, t0.elapsed());
        }
        let layout = Self::layout_of(problem);
        let same = self.solver.is_some()
            && layout == self.layout
            && self.settings.mode == UpdateMode::Update;
        self.layout = layout;
        self.n_eq = self
            .layout
            .iter()
            .filter(|k| matches!(k, RowKind::Equality(_)))
            .count();
        self.fill(problem);
        let q: Vec<f64> = problem.q.iter().copied().collect();
        let updated = same && {
            let s = self.solver.as_mut().expect("checked");
            s.update_P(&self.p_vals).is_ok()
                && s.update_q(&q).is_ok()
                && s.update_A(&self.a_vals).is_ok()
                && s.update_b(&self.b).is_ok()
        };
        if updated {
            self.updates += 1;
        } else {
            let (pm, am) = self.patterns();
            let mut cones = Vec::new();
            if self.n_eq > 0 {
                cones.push(SupportedConeT::ZeroConeT(self.n_eq));
            }
            if self.layout.len() > self.n_eq {
                cones.push(SupportedConeT::NonnegativeConeT(
                    self.layout.len() - self.n_eq,
                ));
            }
            match DefaultSolver::new(&pm, &q, &am, &self.b, &cones, self.clarabel_settings()) {
                Ok(s) => self.solver = Some(s),
                Err(_) => {
                    self.solver = None;
                    return QpSolution::failed(QpStatus::InvalidInput, 0, t0.elapsed());
                }
            }
            self.rebuilds += 1;
        }
        let solver = self.solver.as_mut().expect("set above");
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::SolvedInaccurate,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::DualInfeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            _ => QpStatus::NumericalError,
        };
        let solve_time = Duration::from_secs_f64(sol.solve_time);
        if status != QpStatus::Solved {
            return QpSolution::failed(status, sol.iterations, solve_time);
        }
        let x = SVector::<f64, N>::from_column_slice(&sol.x);
        let mut y = SVector::<f64, M>::zeros();
        let mut z = SVector::<f64, N>::zeros();
        for (r, &k) in self.layout.iter().enumerate() {
            let (i, v) = match k {
                RowKind::Equality(i) | RowKind::Upper(i) => (i, sol.z[r]),
                RowKind::Lower(i) => (i, -sol.z[r]),
            };
            if i < M {
                y[i] += v;
            } else {
                z[i - M] += v;
            }
        }
        QpSolution {
            status,
            x,
            y,
            z,
            iterations: sol.iterations,
            solve_time,
            residuals: problem.residuals(&x, &y, &z),
        }
    }
}
