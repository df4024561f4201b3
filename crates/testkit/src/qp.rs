//! Random strictly convex QPs shaped like the I-VF QP (7 variables, 4 equality and 2 interval
//! rows), deterministic by seed (SplitMix64, so the QP tests need no `rand`).

use ivf_qp::QpProblem;
use nalgebra::{SMatrix, SVector};

/// SplitMix64: a tiny deterministic generator.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// A feasible strictly convex problem: 4 equality rows, 2 interval rows, optional bounds,
/// built around a known feasible point.
pub fn random_problem(rng: &mut Rng, bounds: bool) -> QpProblem<7, 6> {
    let g = SMatrix::<f64, 7, 7>::from_fn(|_, _| rng.range(-1.0, 1.0));
    let p = g * g.transpose() * 0.3 + SMatrix::<f64, 7, 7>::identity() * rng.range(0.05, 2.0);
    let q = SVector::<f64, 7>::from_fn(|_, _| rng.range(-3.0, 3.0));
    let a = SMatrix::<f64, 6, 7>::from_fn(|_, _| rng.range(-1.0, 1.0));
    let x0 = SVector::<f64, 7>::from_fn(|_, _| rng.range(-0.5, 0.5));
    let ax = a * x0;
    let mut l = ax;
    let mut u = ax;
    for i in [1, 2] {
        let w = rng.range(0.0, 0.3);
        l[i] = ax[i] - rng.range(0.0, w);
        u[i] = l[i] + w;
        l[i] = l[i].min(ax[i]);
        u[i] = u[i].max(ax[i]);
    }
    let mut prob = QpProblem::new(p, q, a, l, u);
    if bounds {
        prob.lb = SVector::from_fn(|i, _| x0[i] - rng.range(0.0, 0.6));
        prob.ub = SVector::from_fn(|i, _| x0[i] + rng.range(0.0, 0.6));
    }
    prob
}
