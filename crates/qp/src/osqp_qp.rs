//! OSQP (ADMM) behind [`QpSolver`]: set up once with a dense pattern (rows of `A`, then one
//! identity row per variable bound), then values updated and warm-started on every solve.

use crate::convex::is_psd;
use crate::problem::{QpProblem, QpSolution, QpSolver, QpStatus};
use nalgebra::SVector;
use osqp::{CscMatrix, Problem, Settings, Status};
use std::borrow::Cow;
use std::time::Instant;

/// OSQP's infinity.
const OSQP_INFTY: f64 = 1e30;

pub use crate::settings::OsqpSettings;

fn to_osqp(s: OsqpSettings) -> Settings {
    Settings::default()
        .verbose(false)
        .eps_abs(s.eps_abs)
        .eps_rel(s.eps_rel)
        .max_iter(s.max_iter)
        .polish(s.polish)
        .polish_refine_iter(10)
        .warm_start(s.warm_start)
        .adaptive_rho_interval(s.adaptive_rho_interval)
}

/// OSQP with its persistent workspace and buffers.
pub struct OsqpSolver<const N: usize, const M: usize> {
    /// Settings.
    pub settings: OsqpSettings,
    problem: Option<Problem>,
    p_ptr: Vec<usize>,
    p_idx: Vec<usize>,
    p_vals: Vec<f64>,
    a_ptr: Vec<usize>,
    a_idx: Vec<usize>,
    a_vals: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    q: Vec<f64>,
}

impl<const N: usize, const M: usize> OsqpSolver<N, M> {
    /// A solver with `settings`; set up on the first solve.
    pub fn new(settings: OsqpSettings) -> Self {
        let mut p_ptr = vec![0];
        let mut p_idx = Vec::new();
        for j in 0..N {
            p_idx.extend(0..=j);
            p_ptr.push(p_idx.len());
        }
        let mut a_ptr = vec![0];
        let mut a_idx = Vec::new();
        for j in 0..N {
            a_idx.extend(0..M);
            a_idx.push(M + j);
            a_ptr.push(a_idx.len());
        }
        Self {
            settings,
            problem: None,
            p_vals: vec![0.0; p_idx.len()],
            a_vals: vec![0.0; a_idx.len()],
            p_ptr,
            p_idx,
            a_ptr,
            a_idx,
            l: vec![0.0; M + N],
            u: vec![0.0; M + N],
            q: vec![0.0; N],
        }
    }

    fn fill(&mut self, p: &QpProblem<N, M>) {
        let mut k = 0;
        for j in 0..N {
            for i in 0..=j {
                self.p_vals[k] = p.p[(i, j)];
                k += 1;
            }
        }
        let mut k = 0;
        for j in 0..N {
            for i in 0..M {
                self.a_vals[k] = p.a[(i, j)];
                k += 1;
            }
            self.a_vals[k] = 1.0;
            k += 1;
        }
        let clip = |v: f64| v.clamp(-OSQP_INFTY, OSQP_INFTY);
        for i in 0..M {
            self.l[i] = clip(p.l[i]);
            self.u[i] = clip(p.u[i]);
        }
        for j in 0..N {
            self.l[M + j] = clip(p.lb[j]);
            self.u[M + j] = clip(p.ub[j]);
        }
        self.q.copy_from_slice(p.q.as_slice());
    }

    fn matrices(&self) -> (CscMatrix<'_>, CscMatrix<'_>) {
        let pm = CscMatrix {
            nrows: N,
            ncols: N,
            indptr: Cow::Borrowed(&self.p_ptr),
            indices: Cow::Borrowed(&self.p_idx),
            data: Cow::Borrowed(&self.p_vals),
        };
        let am = CscMatrix {
            nrows: M + N,
            ncols: N,
            indptr: Cow::Borrowed(&self.a_ptr),
            indices: Cow::Borrowed(&self.a_idx),
            data: Cow::Borrowed(&self.a_vals),
        };
        (pm, am)
    }
}

impl<const N: usize, const M: usize> QpSolver<N, M> for OsqpSolver<N, M> {
    fn name(&self) -> &'static str {
        "osqp"
    }

    /// Drop the OSQP workspace (factorisation and warm-start iterates): the next solve sets up
    /// a new one.
    fn reset(&mut self) {
        self.problem = None;
    }

    fn solve(&mut self, problem: &QpProblem<N, M>) -> QpSolution<N, M> {
        let t0 = Instant::now();
        if problem.validate().is_err() {
            return QpSolution::failed(QpStatus::InvalidInput, 0, t0.elapsed());
        }
        if !is_psd(&problem.p) {
            return QpSolution::failed(QpStatus::NonConvex, 0, t0.elapsed());
        }
        self.fill(problem);
        if let Some(mut prob) = self.problem.take() {
            {
                let (pm, am) = self.matrices();
                prob.update_P_A(pm, am);
            }
            prob.update_lin_cost(&self.q);
            prob.update_bounds(&self.l, &self.u);
            self.problem = Some(prob);
        } else {
            let (pm, am) = self.matrices();
            match Problem::new(pm, &self.q, am, &self.l, &self.u, &to_osqp(self.settings)) {
                Ok(p) => self.problem = Some(p),
                Err(osqp::SetupError::NonConvex) => {
                    return QpSolution::failed(QpStatus::NonConvex, 0, t0.elapsed())
                }
                Err(_) => return QpSolution::failed(QpStatus::InvalidInput, 0, t0.elapsed()),
            }
        }
        let prob = self.problem.as_mut().expect("set above");
        let status = prob.solve();
        let (st, sol) = match &status {
            Status::Solved(s) => (QpStatus::Solved, Some(s)),
            Status::SolvedInaccurate(_) => (QpStatus::SolvedInaccurate, None),
            Status::MaxIterationsReached(_) | Status::TimeLimitReached(_) => {
                (QpStatus::MaxIterations, None)
            }
            Status::PrimalInfeasible(_) | Status::PrimalInfeasibleInaccurate(_) => {
                (QpStatus::PrimalInfeasible, None)
            }
            Status::DualInfeasible(_) | Status::DualInfeasibleInaccurate(_) => {
                (QpStatus::DualInfeasible, None)
            }
            Status::NonConvex(_) => (QpStatus::NonConvex, None),
            _ => (QpStatus::NumericalError, None),
        };
        let iterations = status.iter();
        let solve_time = status.solve_time() + status.polish_time();
        let Some(sol) = sol else {
            return QpSolution::failed(st, iterations, solve_time);
        };
        let x = SVector::<f64, N>::from_column_slice(sol.x());
        let yy = sol.y();
        let y = SVector::<f64, M>::from_fn(|i, _| yy[i]);
        let z = SVector::<f64, N>::from_fn(|j, _| yy[M + j]);
        QpSolution {
            status: st,
            x,
            y,
            z,
            iterations,
            solve_time,
            residuals: problem.residuals(&x, &y, &z),
        }
    }
}
