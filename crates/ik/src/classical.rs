//! The classical null-space projector, eq. (7), (9), (10):
//! `qdot = J^+ xdot_vf + N zeta`, `N = I - pinv(J'_m) J'_m`, `zeta = k grad beta`.

use crate::settings::IkSettings;
use nalgebra::{SMatrix, SVector};

/// Damping `lambda^2` of a pseudo-inverse from the manipulability `w` (Nakamura & Hanafusa
/// 1986): 0 above `w0`, growing to `lambda_0^2` as `w -> 0`.
pub fn damping(settings: &IkSettings, w: f64) -> f64 {
    let w0 = settings.manipulability_threshold;
    if w >= w0 || w0 == 0.0 {
        0.0
    } else {
        let x = 1.0 - w / w0;
        settings.max_damping * settings.max_damping * x * x
    }
}

/// Damped pseudo-inverse `J' (J J' + lambda^2 I)^{-1}` of an `R x 7` matrix, with `lambda`
/// from its manipulability `sqrt(det(J J'))`. Returns the inverse and `lambda^2`.
pub fn damped_pinv<const R: usize>(
    settings: &IkSettings,
    j: &SMatrix<f64, R, 7>,
) -> (SMatrix<f64, 7, R>, f64) {
    let jjt = j * j.transpose();
    // det(J J') from its Cholesky factor; a failed factorisation means rank deficient: w = 0.
    let w = jjt
        .cholesky()
        .map_or(0.0, |c| c.l().diagonal().iter().product::<f64>());
    let mut lambda2 = damping(settings, w);
    // Rank-deficient with no damping configured: add the least damping that keeps it finite.
    if w == 0.0 && lambda2 == 0.0 {
        lambda2 = 1e-12;
    }
    let m = jjt + SMatrix::<f64, R, R>::identity() * lambda2;
    let inv = m.cholesky().map_or(SMatrix::zeros(), |c| c.inverse());
    (j.transpose() * inv, lambda2)
}

/// `qdot` of eq. (7) with `zeta` (already `k grad phi`).
pub fn classical_qdot(
    settings: &IkSettings,
    j: &SMatrix<f64, 6, 7>,
    jm: &SMatrix<f64, 6, 7>,
    xdot_vf: &SVector<f64, 6>,
    zeta: &SVector<f64, 7>,
) -> (SVector<f64, 7>, f64) {
    let (jp, lambda2) = damped_pinv(settings, j);
    // J'_m: rows eta, omega_x', omega_y', omega_z' of J_m.
    let jm4 = SMatrix::<f64, 4, 7>::from_rows(&[jm.row(0), jm.row(3), jm.row(4), jm.row(5)]);
    let (jm4p, _) = damped_pinv(settings, &jm4);
    let n = SMatrix::<f64, 7, 7>::identity() - jm4p * jm4;
    (jp * xdot_vf + n * zeta, lambda2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Q7};

    #[test]
    fn null_space_motion_keeps_eta_and_rotation_rows() {
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(
            &Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]),
            &mut kin,
        );
        let r = ivf_kinematics::so3::exp(&nalgebra::Vector3::new(0.3, -0.2, 0.5));
        let jm = ivf_kinematics::express_in(&r, &kin.jacobian);
        let s = IkSettings::default();
        let zeta = Q7::from_fn(|i, _| 0.1 * (i as f64 - 3.0));
        let (qd, l2) = classical_qdot(&s, &kin.jacobian, &jm, &SVector::zeros(), &zeta);
        assert_eq!(l2, 0.0);
        let t = jm * qd;
        for i in [0, 3, 4, 5] {
            assert!(t[i].abs() < 1e-12, "row {i}: {}", t[i]);
        }
        assert!(
            t[1].abs() + t[2].abs() > 1e-4,
            "null-space motion moves along delta/h"
        );
        // The task part tracks xdot_vf exactly away from singularities.
        let x = SVector::<f64, 6>::from_column_slice(&[0.01, -0.02, 0.03, 0.1, 0.0, -0.1]);
        let (qd, _) = classical_qdot(&s, &kin.jacobian, &jm, &x, &Q7::zeros());
        assert!((kin.jacobian * qd - x).amax() < 1e-12);
    }

    #[test]
    fn finite_at_a_singularity() {
        let kuka = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q7::zeros(), &mut kin);
        let s = IkSettings::default();
        let x = SVector::<f64, 6>::from_column_slice(&[0.0, 0.0, 0.1, 0.0, 0.0, 0.0]);
        let (qd, l2) = classical_qdot(&s, &kin.jacobian, &kin.jacobian, &x, &Q7::from_element(0.1));
        assert!(l2 > 0.0 && qd.iter().all(|v| v.is_finite()) && qd.amax() < 100.0);
    }
}
