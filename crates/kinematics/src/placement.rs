//! The joint-placement model (Pinocchio's way): each revolute joint is a fixed placement from
//! its parent's frame followed by a rotation about the joint's axis.
//!
//! Internally every axis is turned onto z once, at build time: with `A_i` a rotation taking
//! `e_z` to axis `a_i`, `Rot(a_i, q) = A_i RotZ(q) A_i^T`, so the *joint frame* `J_i = L_i A_i`
//! (link frame `L_i` turned so that z is the axis) obeys
//! `J_i = J_{i-1} (A_{i-1}^T O_i A_i) RotZ(q_i)`. The constant in brackets is the stored
//! step; the evaluation is then the same "placement, then RotZ" loop for every joint and the
//! Jacobian reads each axis as the z column of its frame, exactly as for the DH model.

use crate::frame::Frame;
use nalgebra::{Matrix3, Vector3};

/// One revolute joint of a joint-placement model (SI units, radians).
#[derive(Clone, Debug, PartialEq)]
pub struct JointPlacement {
    /// Joint name, used in error messages.
    pub name: String,
    /// Placement of the joint frame in its parent link's frame (URDF `<origin>`), with any
    /// fixed joints before it already folded in.
    pub origin: Frame,
    /// Rotation axis in the joint frame (URDF `<axis>`); normalised when the model is built.
    pub axis: Vector3<f64>,
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Velocity limit, symmetric (rad/s).
    pub velocity: f64,
}

/// The constant transform before joint `i`'s `RotZ(q_i)`, in the previous joint frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlacementStep {
    /// `None` for an exact identity rotation (a pure translation: 45 multiplications saved).
    pub rotation: Option<Matrix3<f64>>,
    pub translation: Vector3<f64>,
}

/// A rotation taking `e_z` to the unit vector `a`; exact signed permutations for the axis
/// directions, so axis-aligned joints stay exact.
pub(crate) fn align_z_to(a: &Vector3<f64>) -> Matrix3<f64> {
    let exact = |k: usize, s: f64| a[k] == s && (0..3).all(|j| j == k || a[j] == 0.0);
    if exact(2, 1.0) {
        return Matrix3::identity();
    }
    if exact(2, -1.0) {
        return Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    }
    for k in 0..2 {
        for s in [1.0, -1.0] {
            if exact(k, s) {
                // Columns (x, y, z) with z = s e_k: a right-handed cyclic choice.
                let z = Vector3::ith(k, s);
                let x = Vector3::ith((k + 1) % 3, 1.0);
                return Matrix3::from_columns(&[x, z.cross(&x), z]);
            }
        }
    }
    // General axis: complete it with the coordinate axis least aligned with it.
    let k = a.iamin();
    let x = Vector3::ith(k, 1.0).cross(a).normalize();
    Matrix3::from_columns(&[x, a.cross(&x), *a])
}

/// The stored steps and the transform from the last joint frame to the last link frame.
pub(crate) fn steps<const N: usize>(
    joints: &[JointPlacement; N],
) -> ([PlacementStep; N], Matrix3<f64>) {
    let mut prev_align_t = Matrix3::identity();
    let steps = std::array::from_fn(|i| {
        let j = &joints[i];
        let align = align_z_to(&j.axis.normalize());
        let rotation = prev_align_t * j.origin.rotation * align;
        let translation = prev_align_t * j.origin.translation;
        prev_align_t = align.transpose();
        PlacementStep {
            rotation: (rotation != Matrix3::identity()).then_some(rotation),
            translation,
        }
    });
    (steps, prev_align_t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3;

    #[test]
    fn alignment_takes_z_to_the_axis_and_is_a_rotation() {
        let axes = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
            Vector3::new(1.0, 1e-9, 0.0).normalize(),
        ];
        for a in axes {
            let r = align_z_to(&a);
            assert!((r * Vector3::z() - a).norm() < 1e-15, "{a:?}");
            assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-15);
            assert!((r.determinant() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn joint_rotation_equals_conjugated_rot_z() {
        let a = Vector3::new(-0.2, 0.9, 0.4).normalize();
        let al = align_z_to(&a);
        let q = 0.83;
        let direct = so3::exp(&(a * q));
        let via = al * so3::exp(&(Vector3::z() * q)) * al.transpose();
        assert!((direct - via).amax() < 1e-15);
    }
}
