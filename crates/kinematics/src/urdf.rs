//! Loading a serial chain from a URDF (`urdf-rs` parses; this module picks the chain from a base
//! link to a tip link and turns it into a joint-placement [`Robot`]).
//!
//! URDF semantics kept exactly: a joint's `<origin xyz rpy>` places its frame in the parent link's
//! frame (`rpy` as `Rz(yaw) Ry(pitch) Rx(roll)`), the child link's frame is the joint frame turned
//! by `q` about `<axis>` (default `1 0 0`, as the URDF specification and Pinocchio have it), fixed
//! joints fold into the next placement, and the TCP is the tip link's frame.

use crate::frame::Frame;
use crate::placement::JointPlacement;
use crate::robot::{ModelError, Robot};
use nalgebra::Vector3;
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// Position limits given to continuous joints (rad, ours): the joint-limit bounds of the pipeline
/// need finite numbers; two turns either way.
pub const CONTINUOUS_LIMIT: f64 = 4.0 * std::f64::consts::PI;

/// Deepest element nesting read from a URDF (the parser recurses per level).
pub const MAX_URDF_DEPTH: usize = 64;
/// Most joints (and most links) of a URDF.
pub const MAX_URDF_JOINTS: usize = 10_000;

/// Refuse a text nested deeper than [`MAX_URDF_DEPTH`] before the recursive parser sees it.
fn check_nesting(text: &str) -> Result<(), ModelError> {
    let (mut depth, mut line) = (0usize, 1usize);
    let mut rest = text;
    while let Some(k) = rest.find('<') {
        line += rest[..k].matches('\n').count();
        let tag = &rest[k..];
        let end = tag.find('>').map_or(tag.len(), |e| e + 1);
        let body = &tag[..end];
        if body.starts_with("</") {
            depth = depth.saturating_sub(1);
        } else if !(body.starts_with("<?") || body.starts_with("<!") || body.ends_with("/>")) {
            depth += 1;
            if depth > MAX_URDF_DEPTH {
                return Err(ModelError::Parse(format!(
                    "line {line}: elements nested more than {MAX_URDF_DEPTH} deep; a URDF needs a few levels"
                )));
            }
        }
        line += body.matches('\n').count();
        rest = &tag[end..];
    }
    Ok(())
}

/// Which chain of a URDF to use: from `base` (default: the root link) to `tip` (default: the
/// single leaf below the base; an error names the candidates when there are several).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UrdfChain {
    /// Base link: the frame the pose and Jacobian are expressed in.
    pub base: Option<String>,
    /// Tip link: the TCP frame.
    pub tip: Option<String>,
}

fn bad(element: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::Urdf {
        element: element.into(),
        reason: reason.into(),
    }
}

fn pose_frame(p: &urdf_rs::Pose) -> Frame {
    Frame {
        rotation: crate::so3::from_rpy(p.rpy[0], p.rpy[1], p.rpy[2]),
        translation: Vector3::from(p.xyz.0),
    }
}

/// The joints from `base` down to `tip`, base first, and the chosen link names.
fn select_chain<'a>(
    robot: &'a urdf_rs::Robot,
    chain: &UrdfChain,
) -> Result<(Vec<&'a urdf_rs::Joint>, String, String), ModelError> {
    let mut links = HashSet::new();
    for l in &robot.links {
        if !links.insert(l.name.as_str()) {
            return Err(bad(format!("link {}", l.name), "defined twice"));
        }
    }
    if links.is_empty() {
        return Err(bad("robot", "has no <link>"));
    }
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
    let mut joint_names = HashSet::new();
    for j in &robot.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(bad(format!("joint {}", j.name), "defined twice"));
        }
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(l.as_str()) {
                return Err(bad(
                    format!("joint {}", j.name),
                    format!("{role} link {l:?} is not a <link> of the file"),
                ));
            }
        }
        if let Some(other) = parent_joint.insert(j.child.link.as_str(), j) {
            return Err(bad(
                format!("link {}", j.child.link),
                format!(
                    "is the child of joints {} and {}; a URDF is a tree (a loop?)",
                    other.name, j.name
                ),
            ));
        }
        children
            .entry(j.parent.link.as_str())
            .or_default()
            .push(j.child.link.as_str());
    }
    let mut roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    roots.sort_unstable();
    let base = match &chain.base {
        Some(b) if links.contains(b.as_str()) => b.clone(),
        Some(b) => return Err(bad(format!("--base {b}"), "is not a <link> of the file")),
        None => match roots.as_slice() {
            [r] => r.to_string(),
            [] => return Err(bad("robot", "has no root link: the joints form a loop")),
            many => {
                return Err(bad(
                    "robot",
                    format!(
                        "has several root links ({}); choose one with --base",
                        many.join(", ")
                    ),
                ))
            }
        },
    };
    let tip = match &chain.tip {
        Some(t) if links.contains(t.as_str()) => t.clone(),
        Some(t) => return Err(bad(format!("--tip {t}"), "is not a <link> of the file")),
        None => {
            // The leaves below the base.
            let mut leaves = Vec::new();
            let mut stack = vec![base.as_str()];
            let mut seen = HashSet::new();
            while let Some(l) = stack.pop() {
                if !seen.insert(l) {
                    return Err(bad(
                        format!("link {l}"),
                        "is reached twice: the joints form a loop",
                    ));
                }
                match children.get(l) {
                    Some(c) => stack.extend(c.iter().copied()),
                    None => leaves.push(l),
                }
            }
            leaves.sort_unstable();
            match leaves.as_slice() {
                [t] => t.to_string(),
                many => {
                    return Err(bad(
                        format!("link {base}"),
                        format!(
                            "has several leaf links below it ({}); choose the tip with --tip",
                            many.join(", ")
                        ),
                    ))
                }
            }
        }
    };
    let mut path = Vec::new();
    let mut at = tip.as_str();
    while at != base {
        let j = parent_joint.get(at).ok_or_else(|| {
            bad(
                format!("--tip {tip}"),
                format!("is not below the base link {base}"),
            )
        })?;
        if path.len() > robot.joints.len() {
            return Err(bad(format!("link {at}"), "lies on a loop of joints"));
        }
        path.push(*j);
        at = j.parent.link.as_str();
    }
    path.reverse();
    Ok((path, base, tip))
}

impl<const N: usize> Robot<N> {
    /// A joint-placement model of the chain `chain` of a URDF text.
    pub fn from_urdf_str(text: &str, chain: &UrdfChain) -> Result<Self, ModelError> {
        check_nesting(text)?;
        let urdf = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        for (what, n) in [("joints", urdf.joints.len()), ("links", urdf.links.len())] {
            if n > MAX_URDF_JOINTS {
                return Err(bad(
                    "robot",
                    format!("has {n} {what}, expected at most {MAX_URDF_JOINTS}"),
                ));
            }
        }
        let (path, base, tip) = select_chain(&urdf, chain)?;
        let mut pending = Frame::identity();
        let mut joints = Vec::with_capacity(N);
        for j in path {
            let offsets = (
                "xyz",
                &j.origin.xyz.0,
                crate::robot::MAX_ORIGIN_M,
                "an offset of at most 1000 m",
            );
            let angles = (
                "rpy",
                &j.origin.rpy.0,
                crate::robot::MAX_ANGLE_RAD,
                "an angle of at most 100 rad",
            );
            for (what, values, max, expected) in [offsets, angles] {
                if let Some((k, v)) = values
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && v.abs() <= max))
                {
                    return Err(bad(
                        format!("joint {}", j.name),
                        format!(
                            "origin {what}[{k}] = {}: expected {expected} in magnitude",
                            crate::show(*v)
                        ),
                    ));
                }
            }
            let origin = pending.compose(&pose_frame(&j.origin));
            let (lower, upper) = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute => {
                    let l = &j.limit;
                    if l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 {
                        return Err(bad(
                            format!("joint {}", j.name),
                            "is revolute without <limit lower=.. upper=.. velocity=..> (or with all three 0); a revolute joint needs its limits",
                        ));
                    }
                    (l.lower, l.upper)
                }
                urdf_rs::JointType::Continuous => (-CONTINUOUS_LIMIT, CONTINUOUS_LIMIT),
                ref other => {
                    return Err(bad(
                        format!("joint {}", j.name),
                        format!(
                            "is {other:?}; only revolute, continuous and fixed joints are supported"
                        ),
                    ))
                }
            };
            if j.mimic.is_some() {
                return Err(bad(
                    format!("joint {}", j.name),
                    "is a mimic joint; a mimic joint cannot be part of the guided chain",
                ));
            }
            pending = Frame::identity();
            joints.push(JointPlacement {
                name: j.name.clone(),
                origin,
                axis: Vector3::from(j.axis.xyz.0),
                lower,
                upper,
                velocity: j.limit.velocity,
            });
        }
        if joints.len() != N {
            let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
            return Err(bad(
                format!("chain {base} -> {tip}"),
                format!(
                    "has {} revolute joints ({}), expected {N}",
                    joints.len(),
                    names.join(", ")
                ),
            ));
        }
        let joints: [JointPlacement; N] = joints
            .try_into()
            .unwrap_or_else(|_| unreachable!("length checked above"));
        Robot::from_placements(
            format!("{} ({base} -> {tip})", urdf.name),
            joints,
            pending,
            Frame::identity(),
        )
    }

    /// Read a URDF file; every error names the file.
    pub fn from_urdf_file(path: &Path, chain: &UrdfChain) -> Result<Self, ModelError> {
        let text = crate::input_file::read_text(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_urdf_str(&text, chain).map_err(|e| ModelError::Invalid {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// A robot file by its extension: `.urdf` (with `chain`) or `.toml` (modified DH; a chain
    /// given for it is an error).
    pub fn from_path(path: &Path, chain: &UrdfChain) -> Result<Self, ModelError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("urdf") => Self::from_urdf_file(path, chain),
            Some(e) if e.eq_ignore_ascii_case("toml") => {
                if chain != &UrdfChain::default() {
                    return Err(ModelError::Invalid {
                        path: path.display().to_string(),
                        reason: "--base/--tip apply to URDF files only".into(),
                    });
                }
                Self::from_toml_file(path)
            }
            _ => Err(ModelError::Invalid {
                path: path.display().to_string(),
                reason: "expected a .toml (modified DH) or .urdf robot file".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{kuka_lbr_med7_r800, KinematicsData, Robot7};
    use nalgebra::SVector;

    const KUKA_URDF: &str = include_str!("../../../robots/kuka_lbr_med7_r800.urdf");

    fn kuka_urdf() -> Robot7 {
        Robot7::from_urdf_str(KUKA_URDF, &UrdfChain::default()).unwrap()
    }

    /// Our URDF of the Med 7, written from the MDH table, is the DH preset to 1e-12: pose and
    /// Jacobian at many configurations spread over the joint ranges.
    #[test]
    fn kuka_urdf_equals_the_dh_preset() {
        let (dh, urdf) = (kuka_lbr_med7_r800(), kuka_urdf());
        assert!((dh.lower() - urdf.lower()).amax() < 1e-12);
        assert!((dh.upper() - urdf.upper()).amax() < 1e-12);
        assert!((dh.velocity_limits() - urdf.velocity_limits()).amax() < 1e-12);
        let (mut a, mut b) = (KinematicsData::new(&dh), KinematicsData::new(&urdf));
        let mut rng = testkit_free_rng(7);
        for _ in 0..2000 {
            let q = SVector::<f64, 7>::from_fn(|i, _| {
                dh.lower()[i] + rng() * (dh.upper()[i] - dh.lower()[i])
            });
            dh.fk_jacobian(&q, &mut a);
            urdf.fk_jacobian(&q, &mut b);
            assert!((a.tcp.translation - b.tcp.translation).amax() < 1e-12);
            assert!((a.tcp.rotation - b.tcp.rotation).amax() < 1e-12);
            assert!((a.jacobian - b.jacobian).amax() < 1e-12, "{q:?}");
        }
    }

    /// A tiny uniform generator (the testkit depends on this crate's public API only through
    /// its own tests; a closure keeps this test self-contained).
    fn testkit_free_rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn err(text: &str, chain: &UrdfChain) -> String {
        Robot7::from_urdf_str(text, chain).unwrap_err().to_string()
    }

    #[test]
    fn chain_selection_and_bad_files_name_the_element() {
        let c = UrdfChain::default();
        assert!(
            err("not xml <", &c).contains("not valid"),
            "{}",
            err("not xml <", &c)
        );
        // A second leaf: the default tip is ambiguous.
        let two_leaves = KUKA_URDF.replace(
            "</robot>",
            r#"<link name="camera"/><joint name="cam" type="fixed"><parent link="link_3"/><child link="camera"/></joint></robot>"#,
        );
        let e = err(&two_leaves, &c);
        assert!(
            e.contains("camera") && e.contains("tcp") && e.contains("--tip"),
            "{e}"
        );
        let tip = UrdfChain {
            tip: Some("tcp".into()),
            ..c.clone()
        };
        assert!(Robot7::from_urdf_str(&two_leaves, &tip).is_ok());
        // A tip off the chain to it has too few joints.
        let e = err(
            &two_leaves,
            &UrdfChain {
                tip: Some("camera".into()),
                ..c.clone()
            },
        );
        assert!(
            e.contains("has 3 revolute joints") && e.contains("expected 7"),
            "{e}"
        );
        let e = err(
            &KUKA_URDF.replace(r#"<parent link="link_4"/>"#, r#"<parent link="nowhere"/>"#),
            &c,
        );
        assert!(e.contains("A5") && e.contains("nowhere"), "{e}");
        let e = err(
            &KUKA_URDF.replacen(r#"type="revolute""#, r#"type="prismatic""#, 1),
            &c,
        );
        assert!(e.contains("A1") && e.contains("Prismatic"), "{e}");
        let e = err(
            &KUKA_URDF.replacen(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#, 1),
            &c,
        );
        assert!(e.contains("A1") && e.contains("axis"), "{e}");
        let e = err(
            &KUKA_URDF.replacen(r#"lower="-2.0943951023931953""#, r#"lower="2.2""#, 1),
            &c,
        );
        assert!(e.contains("A2") && e.contains("lower"), "{e}");
        // A loop: link_0 becomes a child of the flange.
        let looped = KUKA_URDF.replace(
            "</robot>",
            r#"<joint name="back" type="fixed"><parent link="tcp"/><child link="link_0"/></joint></robot>"#,
        );
        let e = err(&looped, &c);
        assert!(e.contains("loop"), "{e}");
        let e = err(
            KUKA_URDF,
            &UrdfChain {
                base: Some("link_5".into()),
                tip: Some("link_2".into()),
            },
        );
        assert!(e.contains("link_2") && e.contains("not below"), "{e}");
        let e = err(
            KUKA_URDF,
            &UrdfChain {
                base: Some("nope".into()),
                tip: None,
            },
        );
        assert!(e.contains("--base nope"), "{e}");
    }

    #[test]
    fn continuous_joints_and_a_sub_chain_load() {
        let cont = KUKA_URDF.replacen(r#"type="revolute""#, r#"type="continuous""#, 1);
        let r = Robot7::from_urdf_str(&cont, &UrdfChain::default()).unwrap();
        assert_eq!(r.upper()[0], CONTINUOUS_LIMIT);
        // From link_0 to link_7 (the flange fixed joint left out): the TCP is 0.126 m shorter.
        let r = Robot7::from_urdf_str(
            KUKA_URDF,
            &UrdfChain {
                base: None,
                tip: Some("link_7".into()),
            },
        )
        .unwrap();
        let mut d = KinematicsData::new(&r);
        r.forward_kinematics(&SVector::zeros(), &mut d);
        assert!((d.tcp.translation.z - 1.14).abs() < 1e-12);
    }

    #[test]
    fn from_path_dispatches_on_the_extension() {
        let dir = std::env::temp_dir().join(format!("ivf-urdf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("kuka.urdf");
        std::fs::write(&p, KUKA_URDF).unwrap();
        assert!(Robot7::from_path(&p, &UrdfChain::default()).is_ok());
        let e = Robot7::from_path(&dir.join("kuka.xml"), &UrdfChain::default()).unwrap_err();
        assert!(e.to_string().contains(".urdf"), "{e}");
        let t = dir.join("kuka.toml");
        std::fs::write(&t, include_str!("../../../robots/kuka_lbr_med7_r800.toml")).unwrap();
        let chain = UrdfChain {
            base: Some("x".into()),
            tip: None,
        };
        let e = Robot7::from_path(&t, &chain).unwrap_err();
        assert!(e.to_string().contains("URDF files only"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
