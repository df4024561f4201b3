//! Rotation-group helpers: hat/vee, exponential and logarithm maps of SO(3).
//!
//! The logarithm is written to stay accurate at both ends of its range: near the identity
//! (Taylor series) and near a half turn, where `R - R^T` vanishes and the axis has to be read
//! from the symmetric part instead.

use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric matrix `[w]x` such that `[w]x v = w x v`.
#[inline]
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Inverse of [`hat`] applied to the skew part of `m`: `vee((m - m^T)/2)`.
#[inline]
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// Exponential map: rotation by `|w|` about `w/|w|` (Rodrigues' formula).
pub fn exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let k = hat(w);
    // sin(t)/t and (1-cos t)/t^2, by Taylor series below 1e-4 rad where the closed forms lose digits.
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    Matrix3::identity() + k * a + k * k * b
}

/// `exp(w) x` without forming the matrix: Rodrigues' formula on the vector,
/// `x + a (w x x) + b (w x (w x x))` with [`exp`]'s coefficients (two cross products instead of
/// a matrix product).
pub fn rotate(w: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let t2 = w.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let wx = w.cross(x);
    x + wx * a + w.cross(&wx) * b
}

/// Logarithm map: the rotation vector `theta u` with `theta` in `[0, pi]` and `exp(log(R)) = R`.
///
/// At `theta = pi` the sign of `u` is arbitrary; it is chosen so that the result is continuous
/// when approached from `theta < pi` along the sign of `vee(R - R^T)`.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    log_with_angle(r).phi
}

/// The logarithm with the angle and its sine and cosine, which callers of the log map often
/// need next (they come for free here).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogResult {
    /// Rotation vector `theta u`.
    pub phi: Vector3<f64>,
    /// `theta` in `[0, pi]`.
    pub theta: f64,
    /// `sin(theta)`.
    pub sin_theta: f64,
    /// `cos(theta)`.
    pub cos_theta: f64,
}

/// [`log`], returning also `theta`, `sin(theta)` and `cos(theta)`.
pub fn log_with_angle(r: &Matrix3<f64>) -> LogResult {
    let cos_t = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s = vee_skew(r); // = sin(theta) u
    let sin_t = s.norm();
    // theta = atan2(sin_t, cos_t), from whichever of acos and asin is well conditioned here
    // (each is half the cost of atan2 in libm; the error stays within an ulp or two of
    // atan2's because the derivative of the chosen inverse is at most sqrt(2)).
    let theta = if cos_t.abs() <= std::f64::consts::FRAC_1_SQRT_2 {
        cos_t.acos()
    } else if cos_t > 0.0 {
        sin_t.min(1.0).asin()
    } else {
        std::f64::consts::PI - sin_t.min(1.0).asin()
    };
    let out = |phi| LogResult {
        phi,
        theta,
        sin_theta: sin_t,
        cos_theta: cos_t,
    };
    if theta < 1e-6 {
        // theta / sin(theta) = 1 + theta^2/6 + O(theta^4)
        return out(s * (1.0 + theta * theta / 6.0));
    }
    if theta < std::f64::consts::PI - 1e-3 {
        return out(s * (theta / sin_t));
    }
    // Near a half turn: (R + R^T)/2 - cos(theta) I = (1 - cos theta) u u^T. Read u from the
    // column with the largest diagonal entry, then fix its sign with sin(theta) u.
    let sym = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos_t;
    let (mut best, mut col) = (sym[(0, 0)], 0);
    for i in 1..3 {
        if sym[(i, i)] > best {
            best = sym[(i, i)];
            col = i;
        }
    }
    let mut u: Vector3<f64> = sym.column(col).into_owned();
    let n = u.norm();
    if n == 0.0 {
        return out(Vector3::zeros());
    }
    u /= n;
    if u.dot(&s) < 0.0 {
        u = -u;
    }
    out(u * theta)
}

/// Geodesic angle between two rotations, in `[0, pi]`.
pub fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    log(&(a.transpose() * b)).norm()
}

/// Rotation about x by `a` (radians).
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation from roll-pitch-yaw angles (radians): `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #[test]
        fn rotate_is_exp_times_the_vector(w in vec3(), x in vec3(), scale in -8.0..1.0f64) {
            // Angles from 1e-8 rad (the series branch) to 17 rad.
            let w = w * 10f64.powf(scale);
            let err = (rotate(&w, &x) - exp(&w) * x).amax();
            prop_assert!(err < 1e-15, "{err:e}");
        }
    }

    #[test]
    fn log_of_identity_is_zero() {
        assert_eq!(log(&Matrix3::identity()), Vector3::zeros());
    }

    #[test]
    fn log_near_half_turn_recovers_axis() {
        let u = Vector3::new(1.0, 2.0, -2.0).normalize();
        for theta in [
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI - 1e-4,
            std::f64::consts::PI,
        ] {
            let w = log(&exp(&(u * theta)));
            assert!(
                (w.norm() - theta).abs() < 1e-9,
                "theta {theta}: {}",
                w.norm()
            );
            assert!(w.normalize().dot(&u).abs() > 1.0 - 1e-9);
        }
    }

    /// The angle from acos / asin equals `atan2(sin, cos)` of the same two numbers to an ulp
    /// or two, on both sides of the switches at pi/4 and 3 pi/4 and near 0 and pi.
    #[test]
    fn angle_matches_atan2_across_the_switches() {
        let u = Vector3::new(0.3, -0.5, 0.8).normalize();
        let q = std::f64::consts::FRAC_PI_4;
        let mut angles = vec![1e-7, 1e-3, 0.3, 2.0, 3.1, std::f64::consts::PI - 2e-3];
        for c in [q, 3.0 * q] {
            for k in -20..=20 {
                angles.push(c + k as f64 * 1e-9);
            }
        }
        for theta in angles {
            let r = exp(&(u * theta));
            let l = log_with_angle(&r);
            let reference = l.sin_theta.atan2(l.cos_theta);
            assert!(
                (l.theta - reference).abs() <= 4.0 * f64::EPSILON * reference.max(1e-3),
                "theta {theta}: {} vs atan2 {reference}",
                l.theta
            );
            assert!(
                (l.theta - theta).abs() < 1e-12,
                "theta {theta}: {}",
                l.theta
            );
        }
    }

    proptest! {
        #[test]
        fn exp_log_round_trip(dir in vec3(), t in 0.0..std::f64::consts::PI) {
            prop_assume!(dir.norm() > 1e-3);
            let w = dir.normalize() * t;
            let r = exp(&w);
            prop_assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-12);
            let back = exp(&log(&r));
            prop_assert!((back - r).abs().max() < 1e-9);
        }
    }
}
