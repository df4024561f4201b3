//! Our dense QP solver for small strictly convex problems: the dual active-set method of
//! Goldfarb & Idnani (Math. Programming 27, 1983), written from the paper.
//!
//! Everything lives on the stack (fixed-size nalgebra types and arrays), a solve makes no heap
//! allocation, iterations are bounded, and each solve first tries the previous solve's active
//! set by one KKT solve (kept only if it is optimal: dual and primal feasible, so the result is
//! the same as a cold start's), else solves cold.
//!
//! With `P = L L'` (`start` factors `P = L_1 D L_1'`, so `L = L_1 D^{1/2}`), the method keeps
//! `J = L^{-T} Q` and an upper-triangular `R` such that `J' N = [R; 0]` for the active normals
//! `N`. Adding a constraint appends a column to `R` after a Householder reflector (or Givens
//! rotations) of `J`'s trailing columns; dropping one restores `R` by rotations.

use crate::problem::{QpProblem, QpSolution, QpSolver, QpStatus};
use nalgebra::{SMatrix, SVector};
use std::time::{Duration, Instant};

/// Settings of the dense solver, with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct GoldfarbIdnaniSettings {
    /// Most active-set changes per solve (adds and drops).
    pub max_iter: u32,
    /// Constraint violation below which a constraint counts as satisfied, relative to
    /// `1 + |bound|`.
    pub primal_tol: f64,
    /// Try the previous solve's active set first.
    pub warm_start: bool,
    /// Measure the solve's wall time (two clock reads).
    pub measure_time: bool,
    /// Compute the KKT residuals of the answer (validation; the control loop does not read
    /// them). Off: `residuals` is all zero.
    pub residuals: bool,
    /// Recompute `x` and the multipliers from the final active set in closed form (removes
    /// the rounding the steps accumulate). Off: `x` and the multipliers are the steps' sums.
    pub refine: bool,
    /// Largest spread of `P`'s Cholesky pivots (`max l_ii / min l_ii`) for which an add
    /// reflects `d = J'n`'s tail into one entry with one Householder reflector instead of
    /// Givens rotations. The reflector is half the arithmetic on `J` (cold solves on the
    /// reference set 10 % faster), but it mixes all of `J_2`'s columns at once, so on an
    /// ill-conditioned `P` the small columns take rounding error relative to the large ones:
    /// always reflecting raised the refined dual residual of the reference set's worst `Q~`
    /// (`P` to 1e6) from 1e-10 to 3e-8; rotations mix two columns at a time. `0`: always
    /// rotate; infinity: always reflect. (ours)
    pub reflect_max_spread: f64,
}

impl Default for GoldfarbIdnaniSettings {
    fn default() -> Self {
        Self {
            max_iter: 200,
            primal_tol: 1e-12,
            warm_start: true,
            measure_time: true,
            residuals: true,
            refine: true,
            reflect_max_spread: 1e2,
        }
    }
}

impl GoldfarbIdnaniSettings {
    /// Builder: `max_iter`.
    pub fn max_iter(mut self, v: u32) -> Self {
        self.max_iter = v;
        self
    }
    /// Builder: `warm_start`.
    pub fn warm_start(mut self, v: bool) -> Self {
        self.warm_start = v;
        self
    }
    /// Builder: `measure_time`.
    pub fn measure_time(mut self, v: bool) -> Self {
        self.measure_time = v;
        self
    }
    /// Builder: `refine`.
    pub fn refine(mut self, v: bool) -> Self {
        self.refine = v;
        self
    }
    /// Builder: `reflect_max_spread`.
    pub fn reflect_max_spread(mut self, v: f64) -> Self {
        self.reflect_max_spread = v;
        self
    }
    /// Builder: `residuals`.
    pub fn residuals(mut self, v: bool) -> Self {
        self.residuals = v;
        self
    }
    /// The control loop's settings: it reads only `x`, so no residuals, no timer (the
    /// controller times the whole step) and no closed-form refinement (without it `x` moves by at most 2.6e-10 relative on the 731 solvable
    /// committed problems; the multipliers are what it repairs, their dual residual reaching
    /// 1e-4; test in `ivf bench-problems`).
    pub fn control_loop() -> Self {
        Self::default()
            .residuals(false)
            .refine(false)
            .measure_time(false)
    }
}

/// One active constraint: candidate index (rows `0..M`, then bounds `M..M+N`) and side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
struct Active {
    index: usize,
    /// `true`: the upper side (`-n'x >= -u`), else the lower side (`n'x >= l`).
    upper: bool,
    equality: bool,
}

impl Active {
    /// Candidate `index` as an equality (its side is free: `multipliers` reads `upper`).
    fn equality(index: usize) -> Self {
        Self {
            index,
            upper: false,
            equality: true,
        }
    }
}

/// The Goldfarb-Idnani solver with its preallocated state. `N` variables, `M` rows.
#[derive(Clone, Debug)]
pub struct GoldfarbIdnani<const N: usize, const M: usize> {
    /// Settings.
    pub settings: GoldfarbIdnaniSettings,
    j: SMatrix<f64, N, N>,
    r: SMatrix<f64, N, N>,
    /// `1 / R_ii` for the active columns: the triangular solves multiply (a division on their
    /// dependency chain costs about 3x a multiplication).
    r_inv: [f64; N],
    active: [Active; N],
    mult: [f64; N],
    n_active: usize,
    x: SVector<f64, N>,
    iterations: u32,
    previous: [Active; N],
    n_previous: usize,
    /// Whether `start` found `P` diagonal (then `J` is diagonal until the first add).
    j_diagonal: bool,
    /// Whether adds reflect or rotate ([`GoldfarbIdnaniSettings::reflect_max_spread`]).
    reflect: bool,
    /// Whether the last solve was the previous active set verified optimal by one KKT solve
    /// (then `J` and `R` were not updated, and `x` is already in closed form).
    guess_kept: bool,
    /// Bit `i`: candidate `i` is active (M + N <= 64 candidates).
    active_mask: u64,
    /// The warm guess's `N_J = J' N` and the unit factor of `N_J' N_J`, kept here so that a solve
    /// does not clear two matrices (two memset calls): each guess reads only what it wrote.
    guess_nj: SMatrix<f64, N, N>,
    guess_l: SMatrix<f64, N, N>,
}

/// Givens rotation of columns `k` and `k + 1` of `j`: `(a, b) <- (c a + s b, -s a + c b)`, on
/// the two contiguous column slices (column-major storage), so the loop vectorises.
#[inline]
fn rotate_columns<const N: usize>(j: &mut SMatrix<f64, N, N>, k: usize, cs: f64, sn: f64) {
    let (left, right) = j.as_mut_slice().split_at_mut((k + 1) * N);
    let (Ok(a), Ok(b)) = (
        <&mut [f64; N]>::try_from(&mut left[k * N..]),
        <&mut [f64; N]>::try_from(&mut right[..N]),
    ) else {
        unreachable!("columns of an N x N matrix have N entries")
    };
    for i in 0..N {
        let (ja, jb) = (a[i], b[i]);
        a[i] = cs * ja + sn * jb;
        b[i] = -sn * ja + cs * jb;
    }
}

enum Step {
    Added,
    /// A redundant equality that already holds.
    Skipped,
    Infeasible,
    /// A warm-start add that would break dual feasibility.
    Rejected,
    MaxIter,
    /// A step length or multiplier became non-finite.
    Numerical,
}

impl Step {
    /// The solve's status when this step ends it, `None` when the solve goes on.
    fn failure(self) -> Option<QpStatus> {
        match self {
            Step::Added | Step::Skipped => None,
            Step::Infeasible | Step::Rejected => Some(QpStatus::PrimalInfeasible),
            Step::MaxIter => Some(QpStatus::MaxIterations),
            Step::Numerical => Some(QpStatus::NumericalError),
        }
    }
}

impl<const N: usize, const M: usize> Default for GoldfarbIdnani<N, M> {
    fn default() -> Self {
        Self::new(GoldfarbIdnaniSettings::default())
    }
}

impl<const N: usize, const M: usize> GoldfarbIdnani<N, M> {
    /// A solver with `settings`.
    pub fn new(settings: GoldfarbIdnaniSettings) -> Self {
        const { assert!(M + N <= 64, "the active-set mask holds 64 candidates") };
        Self {
            settings,
            j: SMatrix::zeros(),
            r: SMatrix::zeros(),
            r_inv: [0.0; N],
            active: [Active::default(); N],
            mult: [0.0; N],
            n_active: 0,
            x: SVector::zeros(),
            iterations: 0,
            previous: [Active::default(); N],
            n_previous: 0,
            guess_kept: false,
            j_diagonal: false,
            reflect: false,
            active_mask: 0,
            guess_nj: SMatrix::zeros(),
            guess_l: SMatrix::zeros(),
        }
    }

    /// Normal `n` and bound `b` of candidate `c` on one side, as `n'x >= b`.
    #[inline]
    fn constraint(p: &QpProblem<N, M>, c: Active) -> (SVector<f64, N>, f64) {
        let (lo, hi) = Self::bounds(p, c.index);
        let n = if c.index < M {
            p.a.row(c.index).transpose()
        } else {
            let mut e = SVector::zeros();
            e[c.index - M] = 1.0;
            e
        };
        if c.upper {
            (-n, -hi)
        } else {
            (n, lo)
        }
    }

    /// `J' n` for candidate `c`'s normal `n`: a bound's normal is `+-e_i`, so its `J' n` is
    /// row `i` of `J` (no products).
    #[inline]
    fn j_t(&self, n: SVector<f64, N>, c: Active) -> SVector<f64, N> {
        if c.index < M {
            self.j.transpose() * n
        } else {
            let row = self.j.row(c.index - M).transpose();
            if c.upper {
                -row
            } else {
                row
            }
        }
    }

    /// `J' v` while `J` is `start`'s (before any add): a diagonal `J` scales.
    #[inline]
    fn start_j_t(&self, v: &SVector<f64, N>) -> SVector<f64, N> {
        if self.j_diagonal {
            v.component_mul(&self.j.diagonal())
        } else {
            self.j.transpose() * v
        }
    }

    /// `J v` while `J` is `start`'s (before any add): a diagonal `J` scales.
    #[inline]
    fn start_j(&self, v: &SVector<f64, N>) -> SVector<f64, N> {
        if self.j_diagonal {
            v.component_mul(&self.j.diagonal())
        } else {
            self.j * v
        }
    }

    /// Bounds `(lo, hi)` of candidate `i`: rows `0..M`, then variables.
    #[inline]
    fn bounds(p: &QpProblem<N, M>, i: usize) -> (f64, f64) {
        if i < M {
            (p.l[i], p.u[i])
        } else {
            (p.lb[i - M], p.ub[i - M])
        }
    }

    /// Value `n'x` of candidate `i` (unsigned) and its bounds.
    #[inline]
    fn row_value(p: &QpProblem<N, M>, x: &SVector<f64, N>, i: usize) -> (f64, f64, f64) {
        let (lo, hi) = Self::bounds(p, i);
        let v = if i < M {
            p.a.row(i).dot(&x.transpose())
        } else {
            x[i - M]
        };
        (v, lo, hi)
    }

    /// Masks of this problem's candidates: equalities (`lo == hi`) and those with a finite
    /// side (the others can never be violated). One scan serves the warm and the cold path.
    #[inline]
    fn classify(p: &QpProblem<N, M>) -> (u64, u64) {
        let (mut equal, mut bounded) = (0u64, 0u64);
        for i in 0..M + N {
            let (lo, hi) = Self::bounds(p, i);
            equal |= u64::from(lo == hi) << i;
            bounded |= u64::from(lo != f64::NEG_INFINITY || hi != f64::INFINITY) << i;
        }
        (equal, bounded)
    }

    /// Cold start's equality phase, all at once: append the `k` equality normals to the
    /// factorisation as the adds would (`d = J'n`, its tail rotated into one entry by Givens
    /// rotations of `J`), then take the equality-constrained minimiser in closed form,
    /// `x = x_u + J_1 R^{-T} (b - N_E' x_u)` with multipliers `u = R^{-1} R^{-T} (b - N_E' x_u)`
    /// (`P x + q = N_E u`). The same `J` and `R` as `k` adds (up to the signs the adds' side
    /// choices give, which the method does not depend on), without their `k` primal and dual
    /// steps. Returns `false` when the equalities are more than `N` or (numerically) dependent;
    /// `J` is then no longer `start`'s and the caller restarts.
    fn add_equalities(&mut self, p: &QpProblem<N, M>, equal: u64) -> bool {
        let k = equal.count_ones() as usize;
        if k > N {
            return false;
        }
        let mut rhs = [0.0; N];
        let mut bits = equal;
        for m in 0..k {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let c = Active::equality(i);
            let (n, b) = Self::constraint(p, c);
            rhs[m] = b - n.dot(&self.x);
            // (Before the first rotation a diagonal J scales: `start_j_t`, written out because
            // calling it here made cold solves 12 % slower, by code layout.)
            let d = if m == 0 && self.j_diagonal {
                n.component_mul(&self.j.diagonal())
            } else {
                self.j.transpose() * n
            };
            let scale = d.norm_squared();
            self.append(d, c, 0.0);
            let pivot = self.r[(m, m)];
            // (NaN fails too.)
            if pivot.is_nan() || pivot * pivot <= 1e-24 * scale {
                return false;
            }
        }
        // R' w = rhs, x = x_u + J_1 w, then R u = w.
        let w = self.solve_rt(&rhs);
        for (i, wi) in w[..k].iter().enumerate() {
            self.x += self.j.column(i) * *wi;
        }
        for i in (0..k).rev() {
            let mut acc = w[i];
            for m in i + 1..k {
                acc -= self.r[(i, m)] * self.mult[m];
            }
            self.mult[i] = acc * self.r_inv[i];
        }
        self.iterations += k as u32;
        true
    }

    /// The mask of the active set, after any change of it.
    fn sync_mask(&mut self) {
        self.active_mask = self.active[..self.n_active]
            .iter()
            .fold(0, |m, a| m | 1 << a.index);
    }

    /// Add constraint `c`, taking partial steps (and dropping constraints) as needed.
    /// `forced`: a warm-start add, which must be a full step with a non-negative multiplier.
    fn add(&mut self, p: &QpProblem<N, M>, mut c: Active, forced: bool) -> Step {
        let mut u_new = 0.0;
        loop {
            if self.iterations >= self.settings.max_iter {
                return Step::MaxIter;
            }
            let (np, bp) = Self::constraint(p, c);
            let s = np.dot(&self.x) - bp;
            if c.equality && s > 0.0 && u_new == 0.0 {
                // Approach an equality from the side it is violated on (counted, so that no
                // path through this loop is unbounded).
                c.upper = !c.upper;
                self.iterations += 1;
                continue;
            }
            let q = self.n_active;
            let d = self.j_t(np, c);
            // Primal direction z = J2 d2, dual direction r = R^{-1} d1.
            let mut z = SVector::<f64, N>::zeros();
            for k in q..N {
                z += self.j.column(k) * d[k];
            }
            let mut r = [0.0; N];
            for i in (0..q).rev() {
                let mut acc = d[i];
                for k in i + 1..q {
                    acc -= self.r[(i, k)] * r[k];
                }
                r[i] = acc * self.r_inv[i];
            }
            // Partial step: the first active inequality whose multiplier reaches zero.
            let (mut t1, mut drop) = (f64::INFINITY, usize::MAX);
            for k in 0..q {
                if !self.active[k].equality && r[k] > 0.0 {
                    let t = self.mult[k] / r[k];
                    if t < t1 {
                        t1 = t;
                        drop = k;
                    }
                }
            }
            if r[..q].iter().any(|v| !v.is_finite()) || !s.is_finite() {
                return Step::Numerical;
            }
            let zn = z.dot(&np);
            let scale = np.norm_squared().max(1e-300);
            let t2 = if zn > 1e-14 * scale {
                -s / zn
            } else {
                f64::INFINITY
            };
            if forced && (!t2.is_finite() || t2 < -1e-12 || t1 < t2) {
                return Step::Rejected;
            }
            if !t2.is_finite() {
                if c.equality && s.abs() <= self.settings.primal_tol * (1.0 + bp.abs()) {
                    return Step::Skipped;
                }
                if !t1.is_finite() {
                    return Step::Infeasible;
                }
                if drop == usize::MAX {
                    return Step::Numerical;
                }
                // Step in the dual only, then drop the blocking constraint.
                for k in 0..q {
                    self.mult[k] -= t1 * r[k];
                }
                u_new += t1;
                self.drop(drop);
                self.iterations += 1;
                continue;
            }
            if t2.is_nan() || (t1 < t2 && drop == usize::MAX) {
                return Step::Numerical;
            }
            let t = t1.min(t2).max(0.0);
            self.x += z * t;
            for k in 0..q {
                self.mult[k] -= t * r[k];
            }
            u_new += t;
            self.iterations += 1;
            if t2 <= t1 {
                self.append(d, c, u_new);
                return Step::Added;
            }
            self.drop(drop);
        }
    }

    /// Append a constraint whose `d = J'n` is given: `d`'s tail into one entry, by a reflector
    /// or by rotations ([`GoldfarbIdnaniSettings::reflect_max_spread`]).
    fn append(&mut self, mut d: SVector<f64, N>, c: Active, mult: f64) {
        let q = self.n_active;
        self.r_inv[q] = if self.reflect {
            self.reflect_tail(&mut d)
        } else {
            self.rotate_tail(&mut d);
            1.0 / d[q]
        };
        for i in 0..=q {
            self.r[(i, q)] = d[i];
        }
        self.active[q] = c;
        self.mult[q] = mult;
        self.n_active += 1;
        self.active_mask |= 1 << c.index;
    }

    /// `J_2 <- J_2 G` by Givens rotations from the bottom, `G' d_2 = |d_2| e_1`.
    fn rotate_tail(&mut self, d: &mut SVector<f64, N>) {
        for k in (self.n_active + 1..N).rev() {
            let (a, b) = (d[k - 1], d[k]);
            if b == 0.0 {
                continue;
            }
            let h = (a * a + b * b).sqrt(); // not hypot: 4x slower, and entries here are O(1)
            let (cs, sn) = (a / h, b / h);
            d[k - 1] = h;
            d[k] = 0.0;
            rotate_columns(&mut self.j, k - 1, cs, sn);
        }
    }

    /// `J_2 <- J_2 H` with one reflector `H = I - beta v v'`, `H d_2 = |d_2| e_1` (the diagonal of
    /// `R` stays positive, as with rotations): sets `d_q = |d_2|` and leaves the rest of `d_2`
    /// (zero after `H`) unwritten. Returns `1 / |d_2|`, the new `1 / R_qq`.
    fn reflect_tail(&mut self, d: &mut SVector<f64, N>) -> f64 {
        let q = self.n_active;
        let tail: f64 = (q + 1..N).map(|i| d[i] * d[i]).sum();
        let dq = d[q];
        let norm = (dq * dq + tail).sqrt();
        // v = d_2 - |d_2| e_1 without cancellation (Golub & Van Loan 5.1.3), scaled so that one
        // division gives beta and 1 / |d_2|: with s = |d_2| + |d_q|, v'v = 2 |d_2| s for
        // dq <= 0 (v = [-s, d_tail]) and 2 |d_2| s tail for dq > 0 (v = [-tail, s d_tail]).
        let s = norm + dq.abs();
        let prod = norm * s * tail;
        if !prod.is_normal() {
            // Nothing to fold (tail 0), or entries so far from 1 that prod left the range.
            self.rotate_tail(d);
            return 1.0 / d[q];
        }
        let inv = 1.0 / prod;
        // All of `d` (a fixed-size copy; the tail alone was a call to memcpy); `v[..q]` is unread.
        let mut v: [f64; N] = (*d).into();
        let beta = if dq <= 0.0 {
            v[q] = -s;
            inv * tail
        } else {
            v[q] = -tail;
            for i in q + 1..N {
                v[i] = s * d[i];
            }
            inv
        };
        // w = beta J_2 v, then J_2 -= w v'.
        let mut w = SVector::<f64, N>::zeros();
        for i in q..N {
            w += self.j.column(i) * v[i];
        }
        w *= beta;
        for i in q..N {
            let mut col = self.j.column_mut(i);
            col -= w * v[i];
        }
        // `d`'s tail is left as it was: `append` reads `d[..=q]` only (zeroing it through
        // nalgebra's iterator was 5 % of a cold solve's instructions).
        d[q] = norm;
        inv * s * tail
    }

    /// Drop active constraint `k`, restoring `R` to upper-triangular form.
    fn drop(&mut self, k: usize) {
        let q = self.n_active;
        for col in k..q - 1 {
            for i in 0..N {
                self.r[(i, col)] = self.r[(i, col + 1)];
            }
            self.active[col] = self.active[col + 1];
            self.mult[col] = self.mult[col + 1];
        }
        for i in 0..N {
            self.r[(i, q - 1)] = 0.0;
        }
        self.n_active -= 1;
        self.sync_mask();
        for col in k..self.n_active {
            let (a, b) = (self.r[(col, col)], self.r[(col + 1, col)]);
            if b == 0.0 {
                continue;
            }
            let h = (a * a + b * b).sqrt(); // not hypot: 4x slower, and entries here are O(1)
            let (cs, sn) = (a / h, b / h);
            for c2 in col..self.n_active {
                let (ra, rb) = (self.r[(col, c2)], self.r[(col + 1, c2)]);
                self.r[(col, c2)] = cs * ra + sn * rb;
                self.r[(col + 1, c2)] = -sn * ra + cs * rb;
            }
            self.r[(col + 1, col)] = 0.0;
            rotate_columns(&mut self.j, col, cs, sn);
        }
        for col in k..self.n_active {
            self.r_inv[col] = 1.0 / self.r[(col, col)];
        }
    }

    /// `J = L^{-T}` with `P = L L'`, and the unconstrained minimiser `x = -J J' q`.
    /// A diagonal `P` (the I-VF QP with the Hessian off) skips the factorisation.
    /// Returns `false` if `P` is not positive definite.
    fn start(&mut self, p: &QpProblem<N, M>) -> bool {
        // Branch-free: OR of the off-diagonal entries' bits without the sign (-0.0 is zero).
        let mut off = 0u64;
        for c in 0..N {
            for i in 0..N {
                if i != c {
                    off |= p.p[(i, c)].to_bits() << 1;
                }
            }
        }
        let diagonal = off == 0;
        self.j_diagonal = diagonal;
        if diagonal {
            // The test first, then the square roots and divisions in a loop without an exit,
            // which vectorises (they were a chain of 14 scalar ones).
            let d: [f64; N] = std::array::from_fn(|i| p.p[(i, i)]);
            // (NaN fails too.)
            if !d.iter().fold(true, |ok, &v| ok & (v > 0.0)) {
                return false;
            }
            let s: [f64; N] = std::array::from_fn(|i| 1.0 / d[i].sqrt());
            self.j = SMatrix::zeros();
            for i in 0..N {
                self.j[(i, i)] = s[i];
                self.x[i] = -(s[i] * (s[i] * p.q[i]));
            }
        } else {
            // P = L D L' (unit L), right-looking. Unlike a Cholesky factorisation, the pivot
            // chain holds one division per column and no square root: `D^{-1/2}` comes after,
            // seven independent square roots of the reciprocals. `J = L^{-T} D^{-1/2}`.
            let mut a = p.p;
            let mut d_inv = [0.0; N];
            for k in 0..N {
                let d = a[(k, k)];
                // Not `d <= 0`: a NaN pivot fails too.
                if !(d > 0.0 && d.is_finite()) {
                    return false;
                }
                let inv = 1.0 / d;
                d_inv[k] = inv;
                for c in k + 1..N {
                    let l = a[(c, k)] * inv;
                    for i in c..N {
                        a[(i, c)] -= a[(i, k)] * l;
                    }
                    a[(c, k)] = l;
                }
            }
            // L^{-1} (unit: no division) by forward substitution, column by column; its
            // transpose, columns scaled by D^{-1/2}, is J.
            let s: [f64; N] = std::array::from_fn(|i| d_inv[i].sqrt());
            self.j = SMatrix::zeros();
            for c in 0..N {
                let mut col = [0.0; N];
                col[c] = 1.0;
                self.j[(c, c)] = s[c];
                for i in c + 1..N {
                    let mut acc = -a[(i, c)];
                    for k in c + 1..i {
                        acc -= a[(i, k)] * col[k];
                    }
                    col[i] = acc;
                    self.j[(c, i)] = acc * s[i];
                }
            }
            self.x = -(self.j * (self.j.transpose() * p.q));
        }
        // J's diagonal is 1 / sqrt(d_ii) either way: its spread is the pivots'.
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..N {
            lo = lo.min(self.j[(i, i)]);
            hi = hi.max(self.j[(i, i)]);
        }
        self.reflect = hi <= self.settings.reflect_max_spread * lo;
        // `R` is not cleared: only its upper triangle over the active columns is read (`append`
        // writes rows `..=q` of column `q`; `drop` reads the one subdiagonal entry its shift
        // creates, a former diagonal entry).
        self.n_active = 0;
        self.active_mask = 0;
        true
    }

    fn solve_inner(&mut self, p: &QpProblem<N, M>) -> QpStatus {
        self.iterations = 0;
        if p.validate().is_err() {
            return QpStatus::InvalidInput;
        }
        if !self.start(p) {
            return QpStatus::NonConvex;
        }
        self.guess_kept = false;
        let (equal, bounded) = Self::classify(p);
        if self.settings.warm_start && self.n_previous > 0 && self.try_previous_set(p, equal) {
            self.guess_kept = true;
            return QpStatus::Solved;
        }
        // Equalities first: they are always active.
        if equal != 0 && !self.add_equalities(p, equal) {
            // Dependent equalities: the adds one by one tell redundant from inconsistent.
            self.start(p);
            let mut bits = equal;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if let Some(status) = self.add(p, Active::equality(i), false).failure() {
                    return status;
                }
            }
        }
        loop {
            // The most violated inactive inequality.
            let mut worst = (0.0, usize::MAX, false);
            let mut open = bounded & !self.active_mask;
            while open != 0 {
                let i = open.trailing_zeros() as usize;
                open &= open - 1;
                let (v, lo, hi) = Self::row_value(p, &self.x, i);
                let tol = self.settings.primal_tol;
                let below = lo - v - tol * (1.0 + lo.abs());
                let above = v - hi - tol * (1.0 + hi.abs());
                if below > worst.0 {
                    worst = (below, i, false);
                }
                if above > worst.0 {
                    worst = (above, i, true);
                }
            }
            if worst.1 == usize::MAX {
                return QpStatus::Solved;
            }
            if let Some(status) = self
                .add(
                    p,
                    Active {
                        index: worst.1,
                        upper: worst.2,
                        equality: false,
                    },
                    false,
                )
                .failure()
            {
                return status;
            }
        }
    }

    /// Warm start by verification: take this problem's equalities and the previous solve's
    /// active inequalities (as inequalities, on the same side), solve the KKT system of that
    /// set once, and keep the answer if it is optimal: every inequality multiplier
    /// non-negative, every other candidate satisfied, every set member met to 1e-10 (with
    /// `refine` on, a kept answer then gets one step of iterative refinement). Along a
    /// trajectory the active set rarely changes, so this replaces the adds (the updates of `J`
    /// and `R`) by one small dense solve; otherwise the solve goes on cold from `start`.
    /// With `P^-1 = J J'` (from `start`), `N_J = J' N`, the multipliers solve
    /// `(N_J' N_J) u = b - N' x_u` and `x = x_u + J N_J u` (`x_u` the unconstrained minimiser).
    fn try_previous_set(&mut self, p: &QpProblem<N, M>, equal: u64) -> bool {
        // The guess: equalities of this problem, then the previous inequalities with a finite
        // side that are inequalities now.
        let mut set = [Active::default(); N];
        let mut k = 0;
        let mut mask = equal;
        if equal.count_ones() as usize > N {
            return false;
        }
        let mut bits = equal;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            set[k] = Active::equality(i);
            k += 1;
        }
        for c in &self.previous[..self.n_previous] {
            let (lo, hi) = Self::bounds(p, c.index);
            if mask >> c.index & 1 == 1 || lo == hi || !(if c.upper { hi } else { lo }).is_finite()
            {
                continue;
            }
            if k == N {
                return false;
            }
            set[k] = Active {
                equality: false,
                ..*c
            };
            k += 1;
            mask |= 1 << c.index;
        }
        // N_J = J' N (column m for member m) and the right-hand side b - N' x_u.
        let mut rhs = [0.0; N];
        for (m, c) in set[..k].iter().enumerate() {
            let (n, b) = Self::constraint(p, *c);
            let column = self.start_j_t(&n);
            self.guess_nj.set_column(m, &column);
            rhs[m] = b - n.dot(&self.x);
        }
        // S = N_J' N_J (k x k, in the top-left block) = L D L' (unit L, below the diagonal of
        // `l`; `1/D` in `d_inv`): one division per pivot and none in the two substitutions,
        // which are on the dependency chain. A tiny pivot (dependent members) sends the solve
        // cold.
        let (nj, l) = (&self.guess_nj, &mut self.guess_l);
        let mut d_inv = [0.0; N];
        for i in 0..k {
            // Row i: e_ij = S_ij - sum_m l_im d_m l_jm, kept unscaled (l_ij = e_ij / d_j) in
            // `e` so that the pivot's sum needs no division.
            let mut e = [0.0; N];
            for j in 0..i {
                let mut acc = nj.column(i).dot(&nj.column(j));
                for m in 0..j {
                    acc -= e[m] * l[(j, m)];
                }
                e[j] = acc;
                l[(i, j)] = acc * d_inv[j];
            }
            let mut pivot = nj.column(i).norm_squared();
            let scale = pivot;
            for m in 0..i {
                pivot -= e[m] * l[(i, m)];
            }
            // (NaN fails too.)
            if pivot.is_nan() || pivot <= 1e-12 * scale {
                return false;
            }
            d_inv[i] = 1.0 / pivot;
        }
        let l = &self.guess_l;
        // S u = rhs by L D L' u = rhs.
        let solve_s = |rhs: &[f64; N]| {
            let mut u = [0.0; N];
            for i in 0..k {
                let mut acc = rhs[i];
                for m in 0..i {
                    acc -= l[(i, m)] * u[m];
                }
                u[i] = acc;
            }
            for i in (0..k).rev() {
                let mut acc = u[i] * d_inv[i];
                for m in i + 1..k {
                    acc -= l[(m, i)] * u[m];
                }
                u[i] = acc;
            }
            u
        };
        // x = x_u + J w with w = N_J u.
        let step = |u: &[f64; N], w0: SVector<f64, N>| {
            let mut w = w0;
            for m in 0..k {
                w += nj.column(m) * u[m];
            }
            self.start_j(&w)
        };
        let mut u = solve_s(&rhs);
        let mut x = self.x + step(&u, SVector::zeros());
        // Dual feasibility (to rounding, relative to the largest multiplier).
        let scale = 1.0 + u[..k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if (0..k).any(|m| !u[m].is_finite() || (!set[m].equality && u[m] < -1e-9 * scale)) {
            return false;
        }
        // The members are met, the other candidates satisfied.
        for c in &set[..k] {
            let (n, b) = Self::constraint(p, *c);
            if (n.dot(&x) - b).abs() > 1e-10 * (1.0 + b.abs()) {
                return false;
            }
        }
        let tol = self.settings.primal_tol;
        for i in 0..M + N {
            if mask >> i & 1 == 1 {
                continue;
            }
            let (v, lo, hi) = Self::row_value(p, &x, i);
            if lo - v > tol * (1.0 + lo.abs()) || v - hi > tol * (1.0 + hi.abs()) {
                return false;
            }
        }
        // Kept. (The checks above read the unrefined answer, so that the control loop, which
        // does not refine, keeps the same guesses.)
        if self.settings.refine {
            // One step of iterative refinement of the set's KKT system (`P x + q = N u`,
            // `N' x = b`): the closed form carries P's conditioning into the dual residual
            // (4e-7 on a reference problem with cond(P) 1e6 and multipliers near 1e5), as the
            // cold path's steps do before `finalize`. With `r = P x + q - N u`:
            // `S du = (b - N'x) + N_J' J' r` and `dx = J (N_J du - J' r)`.
            let mut r = p.p * x + p.q;
            let mut rp = [0.0; N];
            for (m, c) in set[..k].iter().enumerate() {
                let (n, b) = Self::constraint(p, *c);
                r -= n * u[m];
                rp[m] = b - n.dot(&x);
            }
            let jr = self.start_j_t(&r);
            for m in 0..k {
                rp[m] += nj.column(m).dot(&jr);
            }
            let du = solve_s(&rp);
            x += step(&du, -jr);
            for m in 0..k {
                u[m] += du[m];
            }
        }
        self.x = x;
        self.active[..k].copy_from_slice(&set[..k]);
        self.mult[..k].copy_from_slice(&u[..k]);
        self.n_active = k;
        self.active_mask = mask;
        self.iterations = 1;
        true
    }

    /// Solve `R_1' w = v` for the leading `q x q` block of `R` (forward substitution).
    fn solve_rt(&self, v: &[f64; N]) -> [f64; N] {
        let mut w = [0.0; N];
        for i in 0..self.n_active {
            let mut acc = v[i];
            for k in 0..i {
                acc -= self.r[(k, i)] * w[k];
            }
            w[i] = acc * self.r_inv[i];
        }
        w
    }

    /// Recompute `x` and the multipliers from the final active set in closed form,
    /// `x = J1 R^{-T} b_A - J2 J2' q`, `u = R^{-1} J1' (P x + q)`, instead of keeping the sum
    /// of the steps: it removes the rounding error the steps accumulate on ill-conditioned `P`.
    fn finalize(&mut self, p: &QpProblem<N, M>) {
        let q = self.n_active;
        let mut b = [0.0; N];
        for (i, bi) in b[..q].iter_mut().enumerate() {
            *bi = Self::constraint(p, self.active[i]).1;
        }
        let w = self.solve_rt(&b);
        let jq = self.j.transpose() * p.q;
        let mut x = SVector::<f64, N>::zeros();
        for k in 0..N {
            let c = if k < q { w[k] } else { -jq[k] };
            x += self.j.column(k) * c;
        }
        self.x = x;
        let g = self.j.transpose() * (p.p * x + p.q);
        for i in (0..q).rev() {
            let mut acc = g[i];
            for k in i + 1..q {
                acc -= self.r[(i, k)] * self.mult[k];
            }
            self.mult[i] = acc * self.r_inv[i];
        }
    }

    /// Multipliers in OSQP's convention from the active set.
    fn multipliers(&self) -> (SVector<f64, M>, SVector<f64, N>) {
        let mut y = SVector::<f64, M>::zeros();
        let mut z = SVector::<f64, N>::zeros();
        for k in 0..self.n_active {
            let a = self.active[k];
            // GI: P x + q = sum u_k n_k; the upper side has n = -a, so its y is +u.
            let v = if a.upper { self.mult[k] } else { -self.mult[k] };
            if a.index < M {
                y[a.index] += v;
            } else {
                z[a.index - M] += v;
            }
        }
        (y, z)
    }
}

impl<const N: usize, const M: usize> QpSolver<N, M> for GoldfarbIdnani<N, M> {
    fn name(&self) -> &'static str {
        "goldfarb-idnani"
    }

    /// Forget the warm-start active set.
    fn reset(&mut self) {
        self.n_previous = 0;
    }

    fn solve(&mut self, problem: &QpProblem<N, M>) -> QpSolution<N, M> {
        let t0 = self.settings.measure_time.then(Instant::now);
        let status = self.solve_inner(problem);
        if status == QpStatus::Solved {
            // A verified guess is in closed form already (and has no factors to refine with).
            if self.settings.refine && !self.guess_kept {
                self.finalize(problem);
            }
        }
        let solve_time = t0.map_or(Duration::ZERO, |t| t.elapsed());
        if status != QpStatus::Solved {
            self.n_previous = 0;
            return QpSolution::failed(status, self.iterations, solve_time);
        }
        self.previous = self.active;
        self.n_previous = self.n_active;
        let (y, z) = self.multipliers();
        QpSolution {
            status,
            x: self.x,
            y,
            z,
            iterations: self.iterations,
            solve_time,
            residuals: if self.settings.residuals {
                problem.residuals(&self.x, &y, &z)
            } else {
                crate::problem::Residuals::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    #[test]
    fn solves_a_textbook_problem() {
        // min (x0-1)^2 + (x1-2.5)^2 s.t. x0 - 2x1 >= -2, -x0 - 2x1 >= -6, -x0 + 2x1 >= -2, x >= 0
        // (Nocedal & Wright, Example 16.4): solution (1.4, 1.7).
        let p = Matrix2::new(2.0, 0.0, 0.0, 2.0);
        let q = Vector2::new(-2.0, -5.0);
        let a = SMatrix::<f64, 3, 2>::new(1.0, -2.0, -1.0, -2.0, -1.0, 2.0);
        let l = nalgebra::Vector3::new(-2.0, -6.0, -2.0);
        let u = nalgebra::Vector3::from_element(f64::INFINITY);
        let mut prob = QpProblem::new(p, q, a, l, u);
        prob.lb = Vector2::zeros();
        let mut s = GoldfarbIdnani::<2, 3>::default();
        for _ in 0..2 {
            let sol = s.solve(&prob);
            assert_eq!(sol.status, QpStatus::Solved);
            assert!((sol.x - Vector2::new(1.4, 1.7)).amax() < 1e-12, "{}", sol.x);
            assert!(sol.residuals.dual < 1e-12 && sol.residuals.primal < 1e-12);
        }
    }

    #[test]
    fn infeasible_and_nonconvex_are_reported() {
        let p = Matrix2::identity();
        let a = SMatrix::<f64, 2, 2>::new(1.0, 1.0, 1.0, 1.0);
        let prob = QpProblem::new(
            p,
            Vector2::zeros(),
            a,
            Vector2::new(1.0, -1.0),
            Vector2::new(1.0, -1.0),
        );
        assert_eq!(
            GoldfarbIdnani::<2, 2>::default().solve(&prob).status,
            QpStatus::PrimalInfeasible
        );
        let mut prob2 = QpProblem::new(
            p,
            Vector2::zeros(),
            a,
            Vector2::new(1.0, 3.0),
            Vector2::new(2.0, 4.0),
        );
        assert_eq!(
            GoldfarbIdnani::<2, 2>::default().solve(&prob2).status,
            QpStatus::PrimalInfeasible
        );
        prob2.p = Matrix2::new(1.0, 0.0, 0.0, -1.0);
        assert_eq!(
            GoldfarbIdnani::<2, 2>::default().solve(&prob2).status,
            QpStatus::NonConvex
        );
        // Dense: indefinite (eigenvalues -1, 3), singular, and one whose second pivot is
        // negative only after elimination (1 - 4/2).
        for p in [
            Matrix2::new(1.0, 2.0, 2.0, 1.0),
            Matrix2::new(1.0, 1.0, 1.0, 1.0),
            Matrix2::new(2.0, 2.0, 2.0, 1.0),
        ] {
            prob2.p = p;
            assert_eq!(
                GoldfarbIdnani::<2, 2>::default().solve(&prob2).status,
                QpStatus::NonConvex,
                "{p}"
            );
        }
        prob2.p = Matrix2::new(1.0, 0.0, 0.0, f64::NAN);
        assert_eq!(
            GoldfarbIdnani::<2, 2>::default().solve(&prob2).status,
            QpStatus::InvalidInput
        );
    }

    /// A row that was an equality in the previous solve and is an interval now is re-added as
    /// an inequality. It used to come back as an equality and stay active with a negative
    /// multiplier: `min 1/2 |x - (2, 0)|^2`, row 0 `x0` (was `= 1`, now in [-1, 1]), row 1
    /// `x0 + x1 <= -1`: the optimum (0.5, -1.5) has row 0 inactive; the old warm start gave
    /// (1, -2).
    #[test]
    fn warm_start_treats_former_equalities_as_inequalities() {
        let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 1.0, 1.0);
        let q = Vector2::new(-2.0, 0.0);
        let before = QpProblem::new(
            Matrix2::identity(),
            q,
            a,
            Vector2::new(1.0, f64::NEG_INFINITY),
            Vector2::new(1.0, 100.0),
        );
        let now = QpProblem::new(
            Matrix2::identity(),
            q,
            a,
            Vector2::new(-1.0, f64::NEG_INFINITY),
            Vector2::new(1.0, -1.0),
        );
        let mut s = GoldfarbIdnani::<2, 2>::default();
        assert!((s.solve(&before).x - Vector2::new(1.0, 0.0)).amax() < 1e-12);
        let sol = s.solve(&now);
        assert_eq!(sol.status, QpStatus::Solved);
        assert!(
            (sol.x - Vector2::new(0.5, -1.5)).amax() < 1e-12,
            "{}",
            sol.x
        );
        assert!(sol.residuals.complementarity < 1e-12);
    }

    /// More equalities than variables (both variables fixed by their bounds and a consistent
    /// equality row): the batch equality phase declines, the adds one by one skip the redundant
    /// one.
    #[test]
    fn more_equalities_than_variables_fall_back_to_single_adds() {
        let a = SMatrix::<f64, 1, 2>::new(1.0, 1.0);
        let mut prob = QpProblem::new(
            Matrix2::identity(),
            Vector2::zeros(),
            a,
            nalgebra::Vector1::new(3.0),
            nalgebra::Vector1::new(3.0),
        );
        prob.lb = Vector2::new(1.0, 2.0);
        prob.ub = Vector2::new(1.0, 2.0);
        let sol = GoldfarbIdnani::<2, 1>::default().solve(&prob);
        assert_eq!(sol.status, QpStatus::Solved);
        assert!((sol.x - Vector2::new(1.0, 2.0)).amax() < 1e-12);
        assert!(sol.residuals.dual < 1e-12, "{:?}", sol.residuals);
        prob.l[0] = 4.0;
        prob.u[0] = 4.0;
        let sol = GoldfarbIdnani::<2, 1>::default().solve(&prob);
        assert_eq!(sol.status, QpStatus::PrimalInfeasible);
    }

    #[test]
    fn redundant_equalities_are_accepted() {
        let a = SMatrix::<f64, 2, 2>::new(1.0, 1.0, 2.0, 2.0);
        let prob = QpProblem::new(
            Matrix2::identity(),
            Vector2::zeros(),
            a,
            Vector2::new(1.0, 2.0),
            Vector2::new(1.0, 2.0),
        );
        let sol = GoldfarbIdnani::<2, 2>::default().solve(&prob);
        assert_eq!(sol.status, QpStatus::Solved);
        assert!((sol.x - Vector2::new(0.5, 0.5)).amax() < 1e-12);
    }
}
