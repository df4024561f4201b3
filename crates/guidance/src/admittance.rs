//! Anisotropic rotational admittance, eq. (4), and its preferred direction `g`.

use ivf_kinematics::so3;
use nalgebra::{Matrix3, Vector3};

/// Preferred rotation direction `g = theta u` (base frame), with `(theta, u)` the axis-angle of
/// `R^d (R^e)^T`: rotating about `u` by `theta` takes the TCP to the target orientation.
#[inline]
pub fn preferred_direction(r_e: &Matrix3<f64>, r_d: &Matrix3<f64>) -> Vector3<f64> {
    orientation_log(r_e, r_d).phi
}

/// The SO(3) log of `R^d (R^e)^T` with its angle, sine and cosine: `g` of eq. (4) is its `phi`,
/// and beta, eq. (8), needs the same log at the same pose (the step computes it once).
#[inline]
pub fn orientation_log(r_e: &Matrix3<f64>, r_d: &Matrix3<f64>) -> so3::LogResult {
    so3::log_with_angle(&(r_d * r_e.transpose()))
}

/// `omega = c ([g] + c_tau <g>) tau`, eq. (4), with `[g] = g g^T/(g^T g + theta_reg^2)`.
///
/// The regularisation makes it finite and continuous at the target orientation (where it becomes
/// the isotropic `c c_tau tau`); `[g]` is even in `g`, so the sign flip of the log map at
/// `theta = pi` leaves it continuous.
#[inline]
pub fn rotational_admittance(
    g: &Vector3<f64>,
    tau: &Vector3<f64>,
    c: f64,
    c_tau: f64,
    theta_reg: f64,
) -> Vector3<f64> {
    let along = g * (g.dot(tau) / (g.norm_squared() + theta_reg * theta_reg));
    // ([g] + c_tau (I - [g])) tau = c_tau tau + (1 - c_tau) [g] tau
    (tau * c_tau + along * (1.0 - c_tau)) * c
}

/// The two parts of eq. (4) that Fig. 4(b) plots: `omega_D = c [g] tau` and
/// `omega_nD = c c_tau <g> tau`.
pub fn split(
    g: &Vector3<f64>,
    tau: &Vector3<f64>,
    c: f64,
    c_tau: f64,
    theta_reg: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let along = g * (g.dot(tau) / (g.norm_squared() + theta_reg * theta_reg));
    (along * c, (tau - along) * (c * c_tau))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preferred_direction_drives_to_target() {
        let r_d = so3::exp(&Vector3::new(0.3, -0.2, 0.9));
        let mut r_e = so3::exp(&Vector3::new(-1.0, 0.5, 0.1));
        for _ in 0..2000 {
            let g = preferred_direction(&r_e, &r_d);
            r_e = so3::exp(&(g * 0.01)) * r_e; // omega = k g, base-frame increment
        }
        assert!(so3::angle_between(&r_e, &r_d) < 1e-6);
    }

    #[test]
    fn g_is_the_rotation_vector_from_the_tcp_to_the_target() {
        let phi = Vector3::new(0.3, -0.5, 0.2);
        let r_e = so3::exp(&Vector3::new(-0.4, 0.1, 0.7));
        let r_d = so3::exp(&phi) * r_e;
        assert!((preferred_direction(&r_e, &r_d) - phi).amax() < 1e-12);
        let log = orientation_log(&r_e, &r_d);
        assert!((log.phi - phi).amax() < 1e-12);
        assert!((log.theta - phi.norm()).abs() < 1e-12);
        // Target and TCP swapped: the opposite rotation.
        assert!((preferred_direction(&r_d, &r_e) + phi).amax() < 1e-12);
    }

    #[test]
    fn the_parts_of_fig_4b_add_up_to_eq_4() {
        let (c, c_tau, reg) = (0.5, 0.2, 1e-3);
        let g = Vector3::new(0.1, -0.4, 0.3);
        let tau = Vector3::new(0.7, 0.2, -0.5);
        let gg = g * g.transpose() / (g.norm_squared() + reg * reg);
        let (d, nd) = split(&g, &tau, c, c_tau, reg);
        assert!((d - gg * tau * c).amax() < 1e-15);
        assert!((nd - (Matrix3::identity() - gg) * tau * (c * c_tau)).amax() < 1e-15);
        let omega = rotational_admittance(&g, &tau, c, c_tau, reg);
        assert!((omega - (d + nd)).amax() < 1e-15);
        assert!((omega - (gg + (Matrix3::identity() - gg) * c_tau) * tau * c).amax() < 1e-15);
    }

    #[test]
    fn torque_along_g_gets_full_compliance() {
        let g = Vector3::new(0.0, 0.0, 0.5);
        let w = rotational_admittance(&g, &Vector3::new(0.0, 0.0, 2.0), 0.5, 0.2, 1e-3);
        assert!((w.z - 0.5 * 2.0 * (1.0 - 0.8 * 1e-6 / (0.25 + 1e-6))).abs() < 1e-12);
        let w = rotational_admittance(&g, &Vector3::new(2.0, 0.0, 0.0), 0.5, 0.2, 1e-3);
        assert!((w.x - 0.2).abs() < 1e-12);
    }

    #[test]
    fn finite_and_continuous_at_target_and_half_turn() {
        let tau = Vector3::new(0.3, -0.4, 0.5);
        let u = Vector3::new(1.0, 1.0, 0.0).normalize();
        let at0 = rotational_admittance(&Vector3::zeros(), &tau, 0.5, 0.2, 1e-3);
        assert!((at0 - tau * 0.1).norm() < 1e-15);
        let near0 = rotational_admittance(&(u * 1e-9), &tau, 0.5, 0.2, 1e-3);
        assert!((near0 - at0).norm() < 1e-9);
        // Across a half turn the log map's axis flips sign; omega must not jump. Two TCP
        // orientations 2e-6 rad apart on either side of the half turn from the target, through
        // preferred_direction (so through the log map near pi, not a hand-made -g).
        let r_d = so3::exp(&Vector3::new(0.2, -0.1, 0.4));
        let pi = std::f64::consts::PI;
        let r_a = so3::exp(&(u * (pi - 1e-6))).transpose() * r_d;
        let r_b = so3::exp(&(u * (pi + 1e-6))).transpose() * r_d;
        let (ga, gb) = (
            preferred_direction(&r_a, &r_d),
            preferred_direction(&r_b, &r_d),
        );
        assert!(ga.dot(&gb) < -9.0, "the log map flips: {ga:?} vs {gb:?}");
        let a = rotational_admittance(&ga, &tau, 0.5, 0.2, 1e-3);
        let b = rotational_admittance(&gb, &tau, 0.5, 0.2, 1e-3);
        assert!((a - b).norm() < 1e-6, "{a:?} vs {b:?}");
    }
}
