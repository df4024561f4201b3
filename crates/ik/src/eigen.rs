//! Eigen-decomposition of a symmetric 7x7 matrix, for convexifying `Q~`: Householder
//! tridiagonalisation, then the implicit symmetric QR iteration with Wilkinson shifts (Golub &
//! Van Loan, algorithms 8.3.1 and 8.3.2). Fixed size, no allocation, bounded iterations.
//!
//! Why not `nalgebra::SymmetricEigen`: the same algorithm, but it forms the tridiagonal basis
//! `Q` explicitly and runs through generic views (1.33 us on the `Q~` of a closed-loop trial,
//! against 0.90 us here); here the rotations act on the identity, and only the eigenvectors a
//! caller asks for are taken back through the reflectors. The QR sweeps are the cost: each
//! rotation waits for the last one's division (its square root is kept off that chain); on the
//! trial's clipped `Q~` about eight sweeps and 28 rotations a decomposition
//! (`cargo bench --bench convexify`: 0.93-0.95 us there, 0.96-0.98 before the reflections ran
//! over whole columns).

use nalgebra::{SMatrix, SVector};

const N: usize = 7;

/// Rows of the stored eigenvectors: `N` padded to an even count, so that a rotation of two
/// columns runs in whole two-lane vectors (the padding row stays zero).
const PADDED: usize = 8;

/// QR sweeps allowed per eigenvalue (EISPACK allows 30; about two are typical).
const MAX_ITERATIONS: usize = 30;

/// The eigenvalues of a symmetric 7x7 matrix, with what is needed to form any eigenvector.
#[derive(Clone, Copy, Debug)]
pub struct SymmetricEigen7 {
    /// Eigenvalues, in no particular order.
    pub eigenvalues: SVector<f64, N>,
    /// Eigenvectors of the tridiagonal matrix, column `i` for eigenvalue `i` (rows `N..` zero).
    z: [[f64; PADDED]; N],
    /// Householder vectors `v_k` (entries `k+1..`, the rest zero) and their `2 / v'v`.
    reflectors: [([f64; N], f64); N - 2],
}

impl SymmetricEigen7 {
    /// Decompose the symmetric `a` (only its lower triangle is read). `None` if an entry is not
    /// finite or the iteration did not converge within its bound.
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        // Scale to a largest entry of 1, so no square below can overflow or underflow.
        let scale = a.amax();
        if !scale.is_finite() {
            return None;
        }
        // The rotations act on the identity (and the zero matrix keeps it). Built in place: the
        // 0.8 kB result was copied twice on its way out.
        let mut out = Self {
            eigenvalues: SVector::zeros(),
            z: [[0.0; PADDED]; N],
            reflectors: [([0.0; N], 0.0); N - 2],
        };
        for (i, col) in out.z.iter_mut().enumerate() {
            col[i] = 1.0;
        }
        if scale == 0.0 {
            return Some(out);
        }
        let inv = 1.0 / scale;
        // Both triangles from the lower one, column by column (`b[j][i]` is entry `(i, j)`): the
        // reflections then run over whole columns, which vectorise.
        let mut b = [[0.0; N]; N];
        for j in 0..N {
            for i in j..N {
                let x = a[(i, j)] * inv;
                b[j][i] = x;
                b[i][j] = x;
            }
        }
        let (mut d, mut e) = tridiagonalise(&mut b, &mut out.reflectors);
        implicit_qr(&mut d, &mut e, &mut out.z)?;
        out.eigenvalues = SVector::from(d) * scale;
        Some(out)
    }

    /// The unit eigenvector of eigenvalue `i`: the tridiagonal one taken back through the
    /// reflectors, `Q z_i = H_0 H_1 ... H_4 z_i`.
    pub fn eigenvector(&self, i: usize) -> SVector<f64, N> {
        let mut x: [f64; N] = std::array::from_fn(|r| self.z[i][r]);
        for (v, beta) in self.reflectors.iter().rev() {
            let s = dot(v, &x) * beta;
            for (xi, vi) in x.iter_mut().zip(v) {
                *xi -= s * vi;
            }
        }
        SVector::from(x)
    }
}

/// `a . b` summed as a tree (depth 3 instead of a chain of 7 additions).
#[inline]
fn dot(a: &[f64; N], b: &[f64; N]) -> f64 {
    let m: [f64; N] = std::array::from_fn(|i| a[i] * b[i]);
    ((m[0] + m[1]) + (m[2] + m[3])) + ((m[4] + m[5]) + m[6])
}

/// Reduce the symmetric `b` (by columns, both triangles) to tridiagonal form `T = Q' B Q` by
/// Householder reflections `H_k = I - beta v v'`. Returns `T`'s diagonal, its sub-diagonal
/// (`e[k]` couples `k` and `k+1`; `e[6] = 0`); the reflectors go to `reflectors` (those of
/// columns already tridiagonal stay as the caller set them). Only the trailing block and
/// column `k` are read at step `k`; the rows above the block are updated too (with `v`'s zeros
/// there, to values never read) so that every loop runs over whole columns.
#[inline(always)]
fn tridiagonalise(
    b: &mut [[f64; N]; N],
    reflectors: &mut [([f64; N], f64); N - 2],
) -> ([f64; N], [f64; N]) {
    let mut d = [0.0; N];
    let mut e = [0.0; N];
    for k in 0..N - 2 {
        // x = B[k+1.., k]; v = x - alpha e_1 with alpha = -sign(x_0) |x| (no cancellation).
        let x0 = b[k][k + 1];
        let tail: f64 = (k + 2..N).map(|i| b[k][i] * b[k][i]).sum();
        d[k] = b[k][k];
        if tail == 0.0 {
            // Already tridiagonal in this column: H_k = I.
            e[k] = x0;
            continue;
        }
        let norm = (x0 * x0 + tail).sqrt();
        let alpha = if x0 > 0.0 { -norm } else { norm };
        let mut v = [0.0; N];
        v[k + 1] = x0 - alpha;
        v[k + 2..N].copy_from_slice(&b[k][k + 2..N]);
        let beta = 2.0 / (v[k + 1] * v[k + 1] + tail);
        e[k] = alpha;
        // p = beta B v (whole columns; only rows k+1.. are used).
        let mut p = [0.0; N];
        for j in k + 1..N {
            let vj = v[j];
            for (pi, bji) in p.iter_mut().zip(&b[j]) {
                *pi += bji * vj;
            }
        }
        let mut pv = 0.0;
        for i in 0..N {
            p[i] *= beta;
            pv += p[i] * v[i];
        }
        // w = p - (beta p'v / 2) v;  B -= v w' + w v'.
        let kk = 0.5 * beta * pv;
        let mut w = [0.0; N];
        for i in 0..N {
            w[i] = p[i] - kk * v[i];
        }
        for j in k + 1..N {
            let (vj, wj) = (v[j], w[j]);
            for ((bji, vi), wi) in b[j].iter_mut().zip(&v).zip(&w) {
                *bji -= vi * wj + wi * vj;
            }
        }
        reflectors[k] = (v, beta);
    }
    d[N - 2] = b[N - 2][N - 2];
    d[N - 1] = b[N - 1][N - 1];
    e[N - 2] = b[N - 2][N - 1];
    (d, e)
}

/// Implicit symmetric QR with Wilkinson shifts on the tridiagonal `(d, e)` (`e[k]` couples `k`
/// and `k+1`; Golub & Van Loan, algorithm 8.3.2, deflating at the bottom, a 2x2 block by its
/// Jacobi rotation), rotating the columns of `z`. On return `d` holds the eigenvalues and `z[i]`
/// the eigenvector of `d[i]` in the basis `z` started in. `None` after
/// `MAX_ITERATIONS * N` sweeps.
fn implicit_qr(d: &mut [f64; N], e: &mut [f64; N], z: &mut [[f64; PADDED]; N]) -> Option<()> {
    let negligible = |e: f64, a: f64, b: f64| e.abs() <= f64::EPSILON * (a.abs() + b.abs());
    let mut end = N - 1;
    let mut sweeps = 0;
    loop {
        // The bottom-most unreduced block [start, end].
        while end > 0 && negligible(e[end - 1], d[end - 1], d[end]) {
            e[end - 1] = 0.0;
            end -= 1;
        }
        if end == 0 {
            return Some(());
        }
        let mut start = end - 1;
        while start > 0 && !negligible(e[start - 1], d[start - 1], d[start]) {
            start -= 1;
        }
        if start > 0 {
            e[start - 1] = 0.0;
        }
        sweeps += 1;
        if sweeps > MAX_ITERATIONS * N {
            return None;
        }
        if end - start == 1 {
            // 2x2: the Jacobi rotation that diagonalises it (Golub & Van Loan 8.5.2).
            let (a, f, g) = (d[start], e[start], d[end]);
            let tau = (g - a) / (2.0 * f);
            let t = 1.0f64.copysign(tau) / (tau.abs() + (1.0 + tau * tau).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            d[start] = a - t * f;
            d[end] = g + t * f;
            e[start] = 0.0;
            rotate(z, start, c, s);
            end -= 1;
            continue;
        }
        // Wilkinson shift from the trailing 2x2, then chase the bulge down.
        let (tmm, tnn, tmn) = (d[end - 1], d[end], e[end - 1]);
        let h = 0.5 * (tmm - tnn);
        let mu = tnn - tmn * tmn / (h + (h * h + tmn * tmn).sqrt().copysign(h));
        let (mut x, mut y) = (d[start] - mu, e[start]);
        for k in start..end {
            // The sweep's dependency chain needs only c^2, s^2 and cs, which one division gives;
            // c, s and r (for z, the bulge and the sub-diagonal) come off the chain.
            let r2 = x * x + y * y;
            if r2 == 0.0 {
                break;
            }
            let inv = 1.0 / r2;
            let (cc, ss, cs) = (x * x * inv, y * y * inv, -(x * y) * inv);
            let r = r2.sqrt();
            let r_inv = r * inv;
            let (c, s) = (x * r_inv, -y * r_inv);
            if k > start {
                e[k - 1] = r;
            }
            let (a, f, g) = (d[k], e[k], d[k + 1]);
            let b = 2.0 * cs * f;
            d[k] = cc * a + ss * g - b;
            d[k + 1] = ss * a + cc * g + b;
            e[k] = cs * (a - g) + f * (cc - ss);
            if k + 1 < end {
                x = e[k];
                y = -s * e[k + 1];
                e[k + 1] *= c;
            }
            rotate(z, k, c, s);
        }
    }
}

/// `[z_k, z_k+1] <- [z_k, z_k+1] G` with `G = [c s; -s c]`.
#[inline]
fn rotate(z: &mut [[f64; PADDED]; N], k: usize, c: f64, s: f64) {
    let (lo, hi) = z.split_at_mut(k + 1);
    for (a, b) in lo[k].iter_mut().zip(hi[0].iter_mut()) {
        let (za, zb) = (*a, *b);
        *a = c * za - s * zb;
        *b = s * za + c * zb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Residual `|A v - l v|`, orthonormality and agreement with nalgebra's eigenvalues.
    fn check(a: &SMatrix<f64, N, N>) {
        let eig = SymmetricEigen7::new(a).expect("converges");
        let norm = a.amax().max(f64::MIN_POSITIVE);
        let v = SMatrix::<f64, N, N>::from_fn(|i, j| eig.eigenvector(j)[i]);
        for j in 0..N {
            let r = (a * v.column(j) - v.column(j) * eig.eigenvalues[j]).amax();
            assert!(
                r <= 1e-13 * norm,
                "residual {r:e} of pair {j} (|A| {norm:e})"
            );
        }
        let o = (v.transpose() * v - SMatrix::<f64, N, N>::identity()).amax();
        assert!(o <= 1e-13, "orthonormality error {o:e}");
        let mut ours: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        let mut theirs: Vec<f64> = nalgebra::SymmetricEigen::new(*a)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        ours.sort_by(f64::total_cmp);
        theirs.sort_by(f64::total_cmp);
        for (x, y) in ours.iter().zip(&theirs) {
            assert!(
                (x - y).abs() <= 1e-13 * norm,
                "eigenvalue {x} vs nalgebra {y}"
            );
        }
    }

    fn symmetric(entries: &[f64]) -> SMatrix<f64, N, N> {
        let g = SMatrix::<f64, N, N>::from_iterator(entries.iter().copied());
        (g + g.transpose()) * 0.5
    }

    #[test]
    fn special_matrices() {
        check(&SMatrix::zeros());
        check(&SMatrix::identity());
        check(&SMatrix::from_diagonal(&SVector::from([
            3.0, -1.0, 2.0, 2.0, 0.0, -5.0, 1e-9,
        ])));
        // Already tridiagonal, a repeated eigenvalue, rank one.
        check(&SMatrix::from_fn(|i, j| match i.abs_diff(j) {
            0 => 2.0,
            1 => -1.0,
            _ => 0.0,
        }));
        check(&SMatrix::from_fn(|i, j| if i == j { 4.0 } else { 1.0 }));
        let u = SVector::<f64, N>::from_fn(|i, _| (i as f64 + 1.0).sqrt());
        check(&(u * u.transpose()));
        // Shaped like `Q~` near the target: I minus a large rank-3 term.
        let j = SMatrix::<f64, 3, N>::from_fn(|i, k| ((3 * k + i) as f64).cos());
        let m = SMatrix::<f64, 3, 3>::new(900.0, 20.0, 0.0, 20.0, -700.0, 5.0, 0.0, 5.0, 50.0);
        check(&(SMatrix::identity() - j.transpose() * m * j));
    }

    #[test]
    fn non_finite_input_is_refused() {
        let mut a = SMatrix::<f64, N, N>::identity();
        a[(5, 2)] = f64::NAN;
        assert!(SymmetricEigen7::new(&a).is_none());
        a[(5, 2)] = f64::INFINITY;
        assert!(SymmetricEigen7::new(&a).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        #[test]
        fn random_symmetric_matrices(
            entries in proptest::collection::vec(-1.0f64..1.0, N * N),
            exponent in -8i32..8,
            sparse in any::<bool>(),
            zeros in proptest::collection::vec(any::<bool>(), N * N),
        ) {
            // Random sparsity patterns too (zero columns below the diagonal skip a reflector).
            let masked: Vec<f64> = entries
                .iter()
                .zip(&zeros)
                .map(|(&x, &z)| if sparse && z { 0.0 } else { x })
                .collect();
            check(&(symmetric(&masked) * 10f64.powi(exponent)));
        }
    }
}
