//! The robot model as data: a chain of revolute joints (a modified-DH table, Craig, or joint
//! placements from a URDF), joint limits, flange and tool transforms, and the TOML robot-file
//! format of the DH form.

use crate::frame::{Frame, XyzRpy};
use crate::placement::{JointPlacement, PlacementStep};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// One revolute joint: its modified-DH parameters and limits (SI units, radians).
///
/// Link transform: `T_i = RotX(alpha) TransX(a) RotZ(q_i + offset) TransZ(d)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name, used in error messages (e.g. `A1`).
    pub name: String,
    /// `alpha_{i-1}` (rad).
    pub alpha: f64,
    /// `a_{i-1}` (m).
    pub a: f64,
    /// `d_i` (m).
    pub d: f64,
    /// Constant added to the joint angle (rad).
    pub offset: f64,
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Velocity limit, symmetric (rad/s).
    pub velocity: f64,
}

/// Why a robot description was rejected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read robot file {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        reason: String,
    },
    /// The TOML did not parse or a field has the wrong type.
    #[error("robot file is not valid: {0}")]
    Parse(String),
    /// The robot has no joint.
    #[error("robot has no joint: at least one [[joints]] entry is needed")]
    NoJoints,
    /// The file describes a different number of joints than the code expects.
    #[error("robot has {found} joints, expected {expected}")]
    JointCount {
        /// Joints in the file.
        found: usize,
        /// Joints this model type holds.
        expected: usize,
    },
    /// A robot file that parses but describes an invalid robot.
    #[error("robot file {path}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong (naming the field).
        reason: String,
    },
    /// A flange or tool rotation is not a rotation matrix.
    #[error("{field}.rotation is not a rotation: |R'R - I| = {orthonormality_error:e}, det R = {det}; expected an orthonormal matrix with det +1 (to 1e-9)")]
    NotARotation {
        /// `flange` or `tool`.
        field: String,
        /// Largest entry of `R'R - I`.
        orthonormality_error: f64,
        /// Determinant.
        det: f64,
    },
    /// A value is NaN or infinite.
    #[error("{field} is {}, expected a finite number", crate::show(*.value))]
    NotFinite {
        /// Which field (e.g. `joints[2].d`).
        field: String,
        /// The value found.
        value: f64,
    },
    /// Position limits are not ordered.
    #[error("joint {joint}: lower limit {} deg is not below upper limit {} deg", crate::show(*.lower), crate::show(*.upper))]
    LimitsNotOrdered {
        /// Joint name.
        joint: String,
        /// Lower limit (deg).
        lower: f64,
        /// Upper limit (deg).
        upper: f64,
    },
    /// A URDF that parses but cannot give the chain (the element is named).
    #[error("URDF {element} {reason}")]
    Urdf {
        /// The element: `joint NAME`, `link NAME`, `chain BASE -> TIP`, `--tip LINK`, ...
        element: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A joint axis of (nearly) zero length.
    #[error("joint {joint}: axis {axis:?} has no direction, expected a non-zero vector")]
    ZeroAxis {
        /// Joint name.
        joint: String,
        /// The axis found.
        axis: [f64; 3],
    },
    /// A value beyond the range a robot arm can have (a typo, or a number meant to break the
    /// model).
    #[error("{field} = {}: expected {expected}", crate::show(*.value))]
    OutOfRange {
        /// Which field (e.g. `joints[2].d`).
        field: String,
        /// The value found.
        value: f64,
        /// The range expected, with its unit.
        expected: &'static str,
    },
    /// A velocity limit is not positive.
    #[error("joint {joint}: velocity limit {} deg/s, expected > 0", crate::show(*.value))]
    BadVelocity {
        /// Joint name.
        joint: String,
        /// The value (deg/s).
        value: f64,
    },
}

/// One joint as written in a robot file (angles in degrees, lengths in metres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// Joint name.
    pub name: String,
    /// `alpha_{i-1}` (deg).
    pub alpha_deg: f64,
    /// `a_{i-1}` (m).
    #[serde(default)]
    pub a: f64,
    /// `d_i` (m).
    #[serde(default)]
    pub d: f64,
    /// Joint-angle offset (deg).
    #[serde(default)]
    pub offset_deg: f64,
    /// Lower position limit (deg).
    pub lower_deg: f64,
    /// Upper position limit (deg).
    pub upper_deg: f64,
    /// Velocity limit (deg/s).
    pub velocity_deg_s: f64,
}

/// A robot file: the TOML form of [`Robot`]. See `robots/kuka_lbr_med7_r800.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Robot name.
    pub name: String,
    /// Flange transform after the last link frame.
    #[serde(default)]
    pub flange: XyzRpy,
    /// Tool (TCP) transform after the flange.
    #[serde(default)]
    pub tool: XyzRpy,
    /// Joints from base to tip.
    pub joints: Vec<JointFile>,
}

/// A serial arm of `N` revolute joints. Immutable once built; evaluation state lives in
/// [`crate::KinematicsData`].
#[derive(Clone, Debug)]
pub struct Robot<const N: usize> {
    /// Robot name.
    pub name: String,
    pub(crate) chain: Chain<N>,
    flange: Frame,
    tool: Frame,
    /// The flange in the last evaluated frame (the DH link frame, or the last joint frame of a
    /// joint-placement model, which differs by that joint's axis alignment).
    frame_to_flange: Frame,
    /// `frame_to_flange * tool`, applied after the last evaluated frame.
    pub(crate) tip: Frame,
    lower: SVector<f64, N>,
    upper: SVector<f64, N>,
    velocity: SVector<f64, N>,
}

/// How the joints are described; both evaluate into the same [`crate::KinematicsData`].
#[derive(Clone, Debug)]
pub(crate) enum Chain<const N: usize> {
    /// Modified DH: the fast path of the presets. Each joint's twist `alpha` is classified.
    Dh {
        joints: [Joint; N],
        twists: [LinkTwistAngle; N],
    },
    /// Joint placements (URDF), axes turned onto z (see [`crate::placement`]).
    Placement {
        joints: [JointPlacement; N],
        steps: [PlacementStep; N],
    },
}

/// A link twist `alpha`: exact 0 and +-90 deg (the usual values) get cheaper, exact products.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LinkTwistAngle {
    Zero,
    PlusHalfPi,
    MinusHalfPi,
    /// `(sin alpha, cos alpha)`.
    General(f64, f64),
}

impl LinkTwistAngle {
    fn of(alpha: f64) -> Self {
        // 1e-12 rad: far below any robot's calibration, far above rounding of a degree value.
        const TOL: f64 = 1e-12;
        if alpha.abs() < TOL {
            LinkTwistAngle::Zero
        } else if (alpha - FRAC_PI_2).abs() < TOL {
            LinkTwistAngle::PlusHalfPi
        } else if (alpha + FRAC_PI_2).abs() < TOL {
            LinkTwistAngle::MinusHalfPi
        } else {
            let (s, c) = alpha.sin_cos();
            LinkTwistAngle::General(s, c)
        }
    }
}

/// The 7-joint arm the I-VF pipeline is written for.
pub type Robot7 = Robot<7>;

fn finite(field: impl Into<String>, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::NotFinite {
            field: field.into(),
            value,
        })
    }
}

/// Longest link length, flange or tool offset of a robot file (m).
pub const MAX_LENGTH_M: f64 = 100.0;
/// Farthest joint origin of a URDF (m).
pub const MAX_ORIGIN_M: f64 = 1e3;
/// Largest angle of a robot file: a twist, an offset, a position limit (rad; about 16 turns).
pub const MAX_ANGLE_RAD: f64 = 100.0;
/// Largest joint velocity limit (rad/s).
pub const MAX_VELOCITY_RAD_S: f64 = 1e3;

fn within(
    field: impl Into<String>,
    value: f64,
    max: f64,
    expected: &'static str,
) -> Result<(), ModelError> {
    let field = field.into();
    finite(field.clone(), value)?;
    if value.abs() <= max {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}

/// Tolerance of the rotation check of flange and tool.
const ROTATION_TOL: f64 = 1e-9;

fn check_rotation(field: &str, r: &nalgebra::Matrix3<f64>) -> Result<(), ModelError> {
    let orthonormality_error = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
    let det = r.determinant();
    if orthonormality_error <= ROTATION_TOL && (det - 1.0).abs() <= ROTATION_TOL {
        Ok(())
    } else {
        Err(ModelError::NotARotation {
            field: field.into(),
            orthonormality_error,
            det,
        })
    }
}

impl<const N: usize> Robot<N> {
    /// Build a modified-DH model from joints and transforms, validating every value.
    pub fn new(
        name: impl Into<String>,
        joints: [Joint; N],
        flange: Frame,
        tool: Frame,
    ) -> Result<Self, ModelError> {
        for (i, j) in joints.iter().enumerate() {
            for (f, v) in [("alpha", j.alpha), ("offset", j.offset)] {
                within(
                    format!("joints[{i}].{f}"),
                    v,
                    MAX_ANGLE_RAD,
                    "at most 100 rad in magnitude",
                )?;
            }
            for (f, v) in [("a", j.a), ("d", j.d)] {
                within(
                    format!("joints[{i}].{f}"),
                    v,
                    MAX_LENGTH_M,
                    "a length of at most 100 m in magnitude",
                )?;
            }
        }
        let limits = std::array::from_fn(|i| {
            let j = &joints[i];
            (j.name.clone(), j.lower, j.upper, j.velocity)
        });
        let chain = Chain::Dh {
            twists: std::array::from_fn(|i| LinkTwistAngle::of(joints[i].alpha)),
            joints,
        };
        Self::assemble(name.into(), limits, chain, flange, flange, tool)
    }

    /// Build a joint-placement model (e.g. from a URDF), validating every value. The axes need
    /// not be unit vectors (they are normalised) but must not be zero.
    pub fn from_placements(
        name: impl Into<String>,
        joints: [JointPlacement; N],
        flange: Frame,
        tool: Frame,
    ) -> Result<Self, ModelError> {
        for (i, j) in joints.iter().enumerate() {
            let what = format!("joint {} (joints[{i}])", j.name);
            for v in j.origin.rotation.iter() {
                finite(format!("{what} origin"), *v)?;
            }
            for v in j.origin.translation.iter() {
                within(
                    format!("{what} origin"),
                    *v,
                    MAX_ORIGIN_M,
                    "an offset of at most 1000 m in magnitude",
                )?;
            }
            check_rotation(&format!("{what} origin"), &j.origin.rotation)?;
            for v in j.axis.iter() {
                finite(format!("{what} axis"), *v)?;
            }
            if j.axis.norm() < 1e-9 {
                return Err(ModelError::ZeroAxis {
                    joint: j.name.clone(),
                    axis: j.axis.into(),
                });
            }
        }
        let limits = std::array::from_fn(|i| {
            let j = &joints[i];
            (j.name.clone(), j.lower, j.upper, j.velocity)
        });
        let (steps, last_align_t) = crate::placement::steps(&joints);
        let chain = Chain::Placement { joints, steps };
        // The flange is given after the last link frame; the evaluation ends in the last joint
        // frame, which differs by that joint's axis alignment.
        let frame_to_flange = Frame {
            rotation: last_align_t,
            translation: nalgebra::Vector3::zeros(),
        }
        .compose(&flange);
        Self::assemble(name.into(), limits, chain, flange, frame_to_flange, tool)
    }

    /// Common checks and fields of both chain kinds.
    fn assemble(
        name: String,
        limits: [(String, f64, f64, f64); N],
        chain: Chain<N>,
        flange: Frame,
        frame_to_flange: Frame,
        tool: Frame,
    ) -> Result<Self, ModelError> {
        if N == 0 {
            return Err(ModelError::NoJoints);
        }
        for (i, (joint, lower, upper, velocity)) in limits.iter().enumerate() {
            for (f, v) in [("lower", lower), ("upper", upper)] {
                within(
                    format!("joints[{i}] ({joint}).{f}"),
                    *v,
                    MAX_ANGLE_RAD,
                    "a position limit of at most 100 rad in magnitude",
                )?;
            }
            within(
                format!("joints[{i}] ({joint}).velocity"),
                *velocity,
                MAX_VELOCITY_RAD_S,
                "a velocity limit of at most 1000 rad/s",
            )?;
            if lower >= upper {
                return Err(ModelError::LimitsNotOrdered {
                    joint: joint.clone(),
                    lower: lower.to_degrees(),
                    upper: upper.to_degrees(),
                });
            }
            if *velocity <= 0.0 {
                return Err(ModelError::BadVelocity {
                    joint: joint.clone(),
                    value: velocity.to_degrees(),
                });
            }
        }
        for (what, f) in [("flange", &flange), ("tool", &tool)] {
            for v in f.rotation.iter() {
                finite(what, *v)?;
            }
            for v in f.translation.iter() {
                within(
                    format!("{what}.xyz"),
                    *v,
                    MAX_LENGTH_M,
                    "an offset of at most 100 m in magnitude",
                )?;
            }
            check_rotation(what, &f.rotation)?;
        }
        Ok(Self {
            name,
            lower: SVector::from_fn(|i, _| limits[i].1),
            upper: SVector::from_fn(|i, _| limits[i].2),
            velocity: SVector::from_fn(|i, _| limits[i].3),
            chain,
            tip: frame_to_flange.compose(&tool),
            frame_to_flange,
            flange,
            tool,
        })
    }

    /// The modified-DH joints, base to tip, if this is a DH model.
    pub fn dh_joints(&self) -> Option<&[Joint; N]> {
        match &self.chain {
            Chain::Dh { joints, .. } => Some(joints),
            Chain::Placement { .. } => None,
        }
    }

    /// The joint placements, base to tip, if this is a joint-placement model.
    pub fn joint_placements(&self) -> Option<&[JointPlacement; N]> {
        match &self.chain {
            Chain::Placement { joints, .. } => Some(joints),
            Chain::Dh { .. } => None,
        }
    }

    /// Joint names, base to tip (kept once, in the chain's joints).
    pub fn joint_names(&self) -> [&str; N] {
        match &self.chain {
            Chain::Dh { joints, .. } => std::array::from_fn(|i| joints[i].name.as_str()),
            Chain::Placement { joints, .. } => std::array::from_fn(|i| joints[i].name.as_str()),
        }
    }

    /// Flange transform after the last link frame.
    pub fn flange(&self) -> &Frame {
        &self.flange
    }

    /// Tool (TCP) transform after the flange.
    pub fn tool(&self) -> &Frame {
        &self.tool
    }

    /// The same robot with another tool transform (checked as in [`Robot::new`]).
    pub fn with_tool(mut self, tool: Frame) -> Result<Self, ModelError> {
        for v in tool.rotation.iter().chain(tool.translation.iter()) {
            finite("tool", *v)?;
        }
        check_rotation("tool", &tool.rotation)?;
        self.tool = tool;
        self.tip = self.frame_to_flange.compose(&tool);
        Ok(self)
    }

    /// Lower position limits (rad).
    pub fn lower(&self) -> &SVector<f64, N> {
        &self.lower
    }

    /// Upper position limits (rad).
    pub fn upper(&self) -> &SVector<f64, N> {
        &self.upper
    }

    /// Velocity limits (rad/s).
    pub fn velocity_limits(&self) -> &SVector<f64, N> {
        &self.velocity
    }

    /// Build from a parsed robot file.
    pub fn from_file_data(file: &RobotFile) -> Result<Self, ModelError> {
        if file.joints.is_empty() {
            return Err(ModelError::NoJoints);
        }
        if file.joints.len() != N {
            return Err(ModelError::JointCount {
                found: file.joints.len(),
                expected: N,
            });
        }
        for (what, t) in [("flange", &file.flange), ("tool", &file.tool)] {
            for (k, v) in t.xyz.iter().chain(t.rpy.iter()).enumerate() {
                let name = if k < 3 { "xyz" } else { "rpy" };
                finite(format!("{what}.{name}[{}]", k % 3), *v)?;
            }
        }
        for (i, j) in file.joints.iter().enumerate() {
            for (f, v) in [
                ("alpha_deg", j.alpha_deg),
                ("a", j.a),
                ("d", j.d),
                ("offset_deg", j.offset_deg),
                ("lower_deg", j.lower_deg),
                ("upper_deg", j.upper_deg),
                ("velocity_deg_s", j.velocity_deg_s),
            ] {
                finite(format!("joints[{i}] ({}).{f}", j.name), v)?;
            }
        }
        let joints = std::array::from_fn(|i| {
            let j = &file.joints[i];
            Joint {
                name: j.name.clone(),
                alpha: j.alpha_deg.to_radians(),
                a: j.a,
                d: j.d,
                offset: j.offset_deg.to_radians(),
                lower: j.lower_deg.to_radians(),
                upper: j.upper_deg.to_radians(),
                velocity: j.velocity_deg_s.to_radians(),
            }
        });
        Self::new(
            file.name.clone(),
            joints,
            file.flange.to_frame(),
            file.tool.to_frame(),
        )
    }

    /// Parse and validate a robot file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        let file: RobotFile = toml::from_str(text)
            .map_err(|e| ModelError::Parse(crate::input_file::toml_error(&e, text)))?;
        Self::from_file_data(&file)
    }

    /// Read, parse and validate a robot file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ModelError> {
        let text = crate::input_file::read_text(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        // Every error names the file.
        Self::from_toml_str(&text).map_err(|e| match e {
            ModelError::Parse(m) => ModelError::Parse(format!("{}: {m}", path.display())),
            other => ModelError::Invalid {
                path: path.display().to_string(),
                reason: other.to_string(),
            },
        })
    }

    /// The robot-file (DH) form of this model, `None` for a joint-placement model. Flange and
    /// tool are written through roll-pitch-yaw, which represents any rotation.
    pub fn to_file_data(&self) -> Option<RobotFile> {
        let joints = self.dh_joints()?;
        let xyzrpy = |f: &Frame| {
            let (r, p, y) = nalgebra::Rotation3::from_matrix_unchecked(f.rotation).euler_angles();
            XyzRpy {
                xyz: f.translation.into(),
                rpy: [r, p, y],
            }
        };
        Some(RobotFile {
            name: self.name.clone(),
            flange: xyzrpy(&self.flange),
            tool: xyzrpy(&self.tool),
            joints: joints
                .iter()
                .map(|j| JointFile {
                    name: j.name.clone(),
                    alpha_deg: j.alpha.to_degrees(),
                    a: j.a,
                    d: j.d,
                    offset_deg: j.offset.to_degrees(),
                    lower_deg: j.lower.to_degrees(),
                    upper_deg: j.upper.to_degrees(),
                    velocity_deg_s: j.velocity.to_degrees(),
                })
                .collect(),
        })
    }

    /// The robot file text for this model, `None` for a joint-placement model.
    pub fn to_toml_string(&self) -> Option<String> {
        self.to_file_data()
            .map(|f| toml::to_string(&f).expect("a RobotFile always serialises"))
    }

    /// Check `q` against the position limits; the error names the first joint outside them.
    pub fn check_limits(&self, q: &SVector<f64, N>) -> Result<(), LimitViolation> {
        for i in 0..N {
            let v = q[i];
            if !v.is_finite() || v < self.lower[i] || v > self.upper[i] {
                return Err(LimitViolation {
                    joint: self.joint_names()[i].to_string(),
                    index: i,
                    value: v,
                    lower: self.lower[i],
                    upper: self.upper[i],
                });
            }
        }
        Ok(())
    }
}

/// ` (X deg)` for a finite angle in degrees; nothing where the degrees overflow.
fn in_degrees(rad: f64) -> String {
    let d = rad.to_degrees();
    if d.is_finite() {
        format!(" ({} deg)", crate::show(d))
    } else {
        String::new()
    }
}

/// A joint position outside its limits (or not finite).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "joint {joint} (q{n}) = {v} rad{deg} is outside its limits [{lo}, {hi}] deg",
    n = index + 1, v = crate::show(*.value), deg = in_degrees(*.value),
    lo = crate::show(lower.to_degrees()), hi = crate::show(upper.to_degrees())
)]
pub struct LimitViolation {
    /// Joint name.
    pub joint: String,
    /// Zero-based joint index.
    pub index: usize,
    /// The value (rad).
    pub value: f64,
    /// Lower limit (rad).
    pub lower: f64,
    /// Upper limit (rad).
    pub upper: f64,
}

/// The KUKA LBR Med 7 R800 (kinematics of the LBR iiwa 7 R800), values of `ivf-math.md`.
/// Tool: identity after the flange (ours).
pub fn kuka_lbr_med7_r800() -> Robot7 {
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2,
    ];
    let d = [0.340, 0.0, 0.400, 0.0, 0.400, 0.0, 0.0];
    let limit_deg = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0];
    let vel_deg = [98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0];
    let joints = std::array::from_fn(|i| Joint {
        name: format!("A{}", i + 1),
        alpha: alpha[i],
        a: 0.0,
        d: d[i],
        offset: 0.0,
        lower: -f64::to_radians(limit_deg[i]),
        upper: f64::to_radians(limit_deg[i]),
        velocity: f64::to_radians(vel_deg[i]),
    });
    Robot::new(
        "KUKA LBR Med 7 R800",
        joints,
        Frame::from_translation(nalgebra::Vector3::new(0.0, 0.0, 0.126)),
        Frame::identity(),
    )
    .expect("the preset is valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_file_round_trips() {
        let kuka = kuka_lbr_med7_r800()
            .with_tool(
                XyzRpy {
                    xyz: [0.01, -0.02, 0.1],
                    rpy: [0.1, -0.2, 0.3],
                }
                .to_frame(),
            )
            .unwrap();
        let text = kuka.to_toml_string().unwrap();
        let back = Robot7::from_toml_str(&text).unwrap();
        assert_eq!(back.name, kuka.name);
        for (a, b) in back
            .dh_joints()
            .unwrap()
            .iter()
            .zip(kuka.dh_joints().unwrap())
        {
            assert_eq!(a.name, b.name);
            for (x, y) in [
                (a.alpha, b.alpha),
                (a.d, b.d),
                (a.lower, b.lower),
                (a.velocity, b.velocity),
            ] {
                assert!((x - y).abs() < 1e-12);
            }
        }
        assert!((back.tool().rotation - kuka.tool().rotation).abs().max() < 1e-12);
        assert!(
            (back.tool().translation - kuka.tool().translation)
                .abs()
                .max()
                < 1e-15
        );
    }

    #[test]
    fn shipped_robot_file_matches_preset() {
        let text = include_str!("../../../robots/kuka_lbr_med7_r800.toml");
        let file = Robot7::from_toml_str(text).unwrap();
        let preset = kuka_lbr_med7_r800();
        assert_eq!(file.name, preset.name);
        assert!((file.lower() - preset.lower()).abs().max() < 1e-12);
        assert!((file.tip.translation - preset.tip.translation).abs().max() < 1e-15);
    }

    fn edited(from: &str, to: &str) -> Result<Robot7, ModelError> {
        let text = include_str!("../../../robots/kuka_lbr_med7_r800.toml");
        assert!(text.contains(from), "{from} not in\n{text}");
        Robot7::from_toml_str(&text.replacen(from, to, 1))
    }

    #[test]
    fn bad_robot_files_are_rejected_with_their_reason() {
        let e = edited("lower_deg = -120.0", "lower_deg = 130.0").unwrap_err();
        assert!(
            matches!(e, ModelError::LimitsNotOrdered { ref joint, .. } if joint == "A2"),
            "{e}"
        );
        let e = edited("velocity_deg_s = 98.0", "velocity_deg_s = -1.0").unwrap_err();
        assert!(
            e.to_string().contains("A1") && e.to_string().contains("velocity"),
            "{e}"
        );
        let e = edited("d = 0.34", "d = nan").unwrap_err();
        assert!(e.to_string().contains("joints[0] (A1).d"), "{e}");
        let e = edited("d = 0.34", "d = \"x\"").unwrap_err();
        assert!(matches!(e, ModelError::Parse(_)), "{e}");
        let e = edited("alpha_deg", "alpha_degrees").unwrap_err();
        assert!(matches!(e, ModelError::Parse(_)), "{e}");
        let e = Robot7::from_toml_str("name = \"x\"\njoints = []\n").unwrap_err();
        assert_eq!(e, ModelError::NoJoints);
        let one = "name = \"x\"\n[[joints]]\nname = \"J\"\nalpha_deg = 0\nlower_deg = -1\nupper_deg = 1\nvelocity_deg_s = 1\n";
        assert_eq!(
            Robot7::from_toml_str(one).unwrap_err(),
            ModelError::JointCount {
                found: 1,
                expected: 7
            }
        );
        assert!(Robot::<1>::from_toml_str(one).is_ok());
    }

    #[test]
    fn flange_and_tool_must_be_rotations() {
        let kuka = kuka_lbr_med7_r800();
        let mut sheared = Frame::identity();
        sheared.rotation[(0, 1)] = 0.01;
        let e = kuka.clone().with_tool(sheared).unwrap_err();
        assert!(
            matches!(e, ModelError::NotARotation { ref field, orthonormality_error, .. }
                if field == "tool" && orthonormality_error > 0.009),
            "{e}"
        );
        let mut mirrored = Frame::identity();
        mirrored.rotation[(2, 2)] = -1.0;
        let e = Robot7::new(
            "m",
            kuka.dh_joints().unwrap().clone(),
            mirrored,
            Frame::identity(),
        )
        .unwrap_err();
        assert!(
            matches!(e, ModelError::NotARotation { ref field, det, .. } if field == "flange" && det < 0.0),
            "{e}"
        );
        let turned = Frame {
            rotation: crate::so3::exp(&nalgebra::Vector3::new(0.1, 0.2, 0.3)),
            translation: nalgebra::Vector3::new(0.0, 0.0, 0.1),
        };
        assert!(kuka.with_tool(turned).is_ok());
    }

    #[test]
    fn robot_file_errors_name_the_file() {
        let text = include_str!("../../../robots/kuka_lbr_med7_r800.toml").replacen(
            "lower_deg = -120.0",
            "lower_deg = 130.0",
            1,
        );
        let path = std::env::temp_dir().join(format!("ivf-robot-{}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let e = Robot7::from_toml_file(&path).unwrap_err().to_string();
        let _ = std::fs::remove_file(&path);
        assert!(
            e.contains(&path.display().to_string()) && e.contains("A2"),
            "{e}"
        );
    }

    #[test]
    fn limit_violation_names_joint_value_and_limit() {
        let kuka = kuka_lbr_med7_r800();
        let mut q = SVector::<f64, 7>::zeros();
        q[3] = 2.2;
        let e = kuka.check_limits(&q).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("A4") && msg.contains("126.051 deg") && msg.contains("[-120, 120] deg"),
            "{msg}"
        );
        // A value of 309 digits is shown with six.
        q[3] = 1e308;
        let msg = kuka.check_limits(&q).unwrap_err().to_string();
        assert!(msg.contains("= 1e308 rad") && msg.len() < 120, "{msg}");
    }
}
