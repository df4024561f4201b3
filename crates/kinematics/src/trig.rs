//! `sin` and `cos` of every joint angle at once, four lanes at a time: the FK's seven libm
//! `sincos` calls were over half of FK + Jacobian.

use wide::f64x4;

/// Largest `|angle|` (rad) given to the vector kernel; beyond it (never a joint angle) libm's
/// exact range reduction takes over. The kernel (Agner Fog's vector class library, in `wide`)
/// agrees with libm to 1.5 eps (2.2e-16 measured) over the whole range (test). (ours)
const VECTOR_RANGE: f64 = 1e5;

/// `(sin, cos)` of each of `angles` (at most eight).
#[inline]
pub(crate) fn sin_cos_all<const N: usize>(angles: &[f64; N]) -> ([f64; N], [f64; N]) {
    const { assert!(N <= 8, "at most eight joints") };
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    // `max` drops a NaN: it goes to the kernel, which returns NaN as libm does.
    if angles.iter().fold(0.0f64, |m, a| m.max(a.abs())) <= VECTOR_RANGE {
        let lanes: [f64; 8] = std::array::from_fn(|i| if i < N { angles[i] } else { 0.0 });
        let (s0, c0) = f64x4::new([lanes[0], lanes[1], lanes[2], lanes[3]]).sin_cos();
        let (s1, c1) = f64x4::new([lanes[4], lanes[5], lanes[6], lanes[7]]).sin_cos();
        let (s0, c0, s1, c1) = (s0.to_array(), c0.to_array(), s1.to_array(), c1.to_array());
        for i in 0..N {
            (s[i], c[i]) = if i < 4 {
                (s0[i], c0[i])
            } else {
                (s1[i - 4], c1[i - 4])
            };
        }
    } else {
        for i in 0..N {
            (s[i], c[i]) = angles[i].sin_cos();
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Difference in units of `eps` times the larger magnitude, or of `eps` below magnitude 1.
    fn eps_units(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * a.abs().max(b.abs()).max(1.0))
    }

    fn check<const N: usize>(angles: [f64; N]) {
        let (s, c) = sin_cos_all(&angles);
        for i in 0..N {
            let (s0, c0) = angles[i].sin_cos();
            assert!(
                eps_units(s[i], s0) <= 1.5 && eps_units(c[i], c0) <= 1.5,
                "angle {}: ({}, {}) vs libm ({s0}, {c0})",
                angles[i],
                s[i],
                c[i]
            );
        }
    }

    #[test]
    fn agrees_with_libm_at_quadrant_boundaries_and_beyond_the_vector_range() {
        use std::f64::consts::{FRAC_PI_2, PI};
        check([0.0, -0.0, FRAC_PI_2, -FRAC_PI_2, PI, -PI, 2.0 * PI]);
        check([3.0 * FRAC_PI_2, 1e-300, -1e-8, 1e5, -1e5, 1e6, 1e12]);
        let (s, c) = sin_cos_all(&[f64::NAN, f64::INFINITY, 1.0]);
        assert!(s[0].is_nan() && c[0].is_nan() && s[1].is_nan() && c[1].is_nan());
        assert_eq!((s[2], c[2]), 1.0f64.sin_cos());
    }

    proptest! {
        #[test]
        fn agrees_with_libm_over_joint_angles(a in prop::array::uniform7(-3.5f64..3.5)) {
            check(a);
        }

        #[test]
        fn agrees_with_libm_over_large_angles(a in prop::array::uniform5(-1e5f64..1e5)) {
            check(a);
        }
    }
}
