//! A rigid transform stored as a rotation matrix and a translation.
//!
//! Kept as a plain matrix pair rather than `Isometry3` because forward kinematics composes
//! rotation matrices directly and every consumer (Jacobian, guidance) reads their columns.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Rigid transform `x -> rotation * x + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Orientation: columns are the frame's axes in the parent frame.
    pub rotation: Matrix3<f64>,
    /// Origin of the frame in the parent frame (m).
    pub translation: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::identity()
    }
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A pure translation.
    pub fn from_translation(t: Vector3<f64>) -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: t,
        }
    }

    /// Composition `self * other` (apply `other` first, then `self`).
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// Orientation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rotation)
    }
}

/// A transform as written in robot files: translation (m) and roll-pitch-yaw (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XyzRpy {
    /// Translation (m).
    #[serde(default)]
    #[serde(deserialize_with = "crate::strict::array")]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad), composed as `Rz(yaw) Ry(pitch) Rx(roll)`.
    #[serde(default)]
    #[serde(deserialize_with = "crate::strict::array")]
    pub rpy: [f64; 3],
}

impl XyzRpy {
    /// The transform these values describe.
    pub fn to_frame(&self) -> Frame {
        Frame {
            rotation: crate::so3::from_rpy(self.rpy[0], self.rpy[1], self.rpy[2]),
            translation: Vector3::from(self.xyz),
        }
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.xyz
            .iter()
            .chain(self.rpy.iter())
            .all(|v| v.is_finite())
    }
}
