//! Convexity check shared by the wrappers of solvers that do not check it themselves.

use nalgebra::SMatrix;

/// Whether symmetric `p` is positive semidefinite up to a relative tolerance `1e-10`: the
/// Cholesky factorisation of `p + 1e-10 max|p| I` exists iff its smallest eigenvalue is positive.
pub fn is_psd<const N: usize>(p: &SMatrix<f64, N, N>) -> bool {
    let shift = 1e-10 * p.amax().max(1.0);
    (p + SMatrix::<f64, N, N>::identity() * shift)
        .cholesky()
        .is_some()
}
