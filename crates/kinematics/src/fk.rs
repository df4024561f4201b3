//! Forward kinematics and the geometric Jacobian, into a preallocated [`KinematicsData`].

use crate::frame::Frame;
use crate::placement::PlacementStep;
use crate::robot::{Chain, Joint, LinkTwistAngle, Robot};
use crate::trig::sin_cos_all;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Preallocated evaluation state for a [`Robot`] (the "Data" of a Model/Data split).
#[derive(Clone, Debug)]
pub struct KinematicsData<const N: usize> {
    /// Joint frame `i` in the base frame: its z axis is joint `i+1`'s axis (the DH link frame;
    /// for a joint-placement model the URDF link frame turned so that z is the axis).
    pub frames: [Frame; N],
    /// The TCP pose in the base frame (`p_e`, `R^e`).
    pub tcp: Frame,
    /// Geometric Jacobian at the TCP, rows `[v; omega]` in base coordinates
    /// (LOCAL_WORLD_ALIGNED). Column i: `[z_i x (p_e - p_i); z_i]`.
    pub jacobian: SMatrix<f64, 6, N>,
}

impl<const N: usize> Default for KinematicsData<N> {
    fn default() -> Self {
        Self {
            frames: [Frame::identity(); N],
            tcp: Frame::identity(),
            jacobian: SMatrix::zeros(),
        }
    }
}

impl<const N: usize> KinematicsData<N> {
    /// Fresh workspace for `robot`.
    pub fn new(_robot: &Robot<N>) -> Self {
        Self::default()
    }
}

impl<const N: usize> Robot<N> {
    /// Every joint frame and the TCP pose at `q`.
    #[inline]
    pub fn forward_kinematics(&self, q: &SVector<f64, N>, data: &mut KinematicsData<N>) {
        match &self.chain {
            Chain::Dh { joints, twists } => dh_frames(joints, twists, q, data),
            Chain::Placement { steps, .. } => placement_frames(steps, q, data),
        }
        data.tcp = data.frames[N - 1].compose(&self.tip);
    }

    /// The TCP Jacobian from the frames of the last [`Robot::forward_kinematics`] call.
    #[inline]
    pub fn jacobian_from_frames(&self, data: &mut KinematicsData<N>) {
        let pe = data.tcp.translation;
        for i in 0..N {
            let f = &data.frames[i];
            let z: Vector3<f64> = f.rotation.column(2).into_owned();
            let v = z.cross(&(pe - f.translation));
            let mut col = data.jacobian.column_mut(i);
            col.fixed_rows_mut::<3>(0).copy_from(&v);
            col.fixed_rows_mut::<3>(3).copy_from(&z);
        }
    }

    /// Forward kinematics and the TCP Jacobian at `q`.
    #[inline]
    pub fn fk_jacobian(&self, q: &SVector<f64, N>, data: &mut KinematicsData<N>) {
        self.forward_kinematics(q, data);
        self.jacobian_from_frames(data);
    }
}

/// Modified-DH frames: `T_i = T_{i-1} RotX(alpha) TransX(a) RotZ(q_i + offset) TransZ(d)`.
#[inline]
fn dh_frames<const N: usize>(
    joints: &[Joint; N],
    twists: &[LinkTwistAngle; N],
    q: &SVector<f64, N>,
    data: &mut KinematicsData<N>,
) {
    // Columns of the running rotation and its origin.
    let (mut x, mut y, mut z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let mut p = Vector3::zeros();
    let angles: [f64; N] = std::array::from_fn(|i| q[i] + joints[i].offset);
    let (sin, cos) = sin_cos_all(&angles);
    for (i, j) in joints.iter().enumerate() {
        // A = R RotX(alpha): x stays, (y, z) turn by alpha. Exact for the common 0 and
        // +-90 deg twists, which skips 12 multiplications per joint.
        let (ay, az) = match twists[i] {
            LinkTwistAngle::Zero => (y, z),
            LinkTwistAngle::PlusHalfPi => (z, -y),
            LinkTwistAngle::MinusHalfPi => (-z, y),
            LinkTwistAngle::General(sa, ca) => (y * ca + z * sa, z * ca - y * sa),
        };
        // Origin: p + R (a, 0, 0) + A (0, 0, d).
        p += x * j.a + az * j.d;
        // R' = A RotZ(theta).
        let (st, ct) = (sin[i], cos[i]);
        let nx = x * ct + ay * st;
        y = ay * ct - x * st;
        x = nx;
        z = az;
        data.frames[i] = Frame {
            rotation: Matrix3::from_columns(&[x, y, z]),
            translation: p,
        };
    }
}

/// Joint-placement frames: `J_i = J_{i-1} S_i RotZ(q_i)` with the stored steps `S_i`.
#[inline]
fn placement_frames<const N: usize>(
    steps: &[PlacementStep; N],
    q: &SVector<f64, N>,
    data: &mut KinematicsData<N>,
) {
    let mut r = Matrix3::identity();
    let mut p = Vector3::zeros();
    let (sin, cos) = sin_cos_all::<N>(&std::array::from_fn(|i| q[i]));
    for (i, s) in steps.iter().enumerate() {
        p += r * s.translation;
        if let Some(rot) = &s.rotation {
            r *= rot;
        }
        let (x, y) = (r.column(0).into_owned(), r.column(1).into_owned());
        let (st, ct) = (sin[i], cos[i]);
        r.set_column(0, &(x * ct + y * st));
        r.set_column(1, &(y * ct - x * st));
        data.frames[i] = Frame {
            rotation: r,
            translation: p,
        };
    }
}

/// Re-express a Jacobian with rows `[v; omega]` in a frame whose axes (base coordinates) are the
/// columns of `rotation`: `blkdiag(R^T, R^T) J`.
#[inline]
pub fn express_in<const N: usize>(
    rotation: &Matrix3<f64>,
    jacobian: &SMatrix<f64, 6, N>,
) -> SMatrix<f64, 6, N> {
    let mut out = SMatrix::<f64, 6, N>::zeros();
    express_in_to(rotation, jacobian, &mut out);
    out
}

/// [`express_in`] into `out` (a control step's buffer: no 6xN temporary to copy).
#[inline]
pub fn express_in_to<const N: usize>(
    rotation: &Matrix3<f64>,
    jacobian: &SMatrix<f64, 6, N>,
    out: &mut SMatrix<f64, 6, N>,
) {
    // Entry (i, c) of a block is column i of R dotted with the block's column c.
    for c in 0..N {
        let (v, w) = (
            jacobian.fixed_view::<3, 1>(0, c),
            jacobian.fixed_view::<3, 1>(3, c),
        );
        for i in 0..3 {
            let axis = rotation.column(i);
            out[(i, c)] = axis.dot(&v);
            out[(i + 3, c)] = axis.dot(&w);
        }
    }
}

/// Singular values of a 6xN Jacobian that describe how well it moves the TCP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// Smallest of the 6 singular values (0 at a singularity).
    pub sigma_min: f64,
    /// Largest singular value.
    pub sigma_max: f64,
    /// Yoshikawa's manipulability `sqrt(det(J J^T))`.
    pub manipulability: f64,
}

/// Conditioning of `J` from its singular values (an SVD of `J` itself: the eigenvalues of
/// `J J^T` would square the condition number and lose the small singular values to rounding).
/// For `N < 6` the missing singular values are zero.
pub fn conditioning<const N: usize>(jacobian: &SMatrix<f64, 6, N>) -> Conditioning {
    // A diagnostic, not on the control path: a dynamic SVD keeps it generic in N.
    let sv = nalgebra::DMatrix::from_column_slice(6, N, jacobian.as_slice()).singular_values();
    let mut sigma = [0.0f64; 6];
    for (k, &v) in sv.iter().enumerate() {
        sigma[k] = v;
    }
    Conditioning {
        sigma_min: sigma.iter().copied().fold(f64::INFINITY, f64::min),
        sigma_max: sigma.iter().copied().fold(0.0, f64::max),
        manipulability: sigma.iter().product(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{kuka_lbr_med7_r800, Robot7};
    use crate::so3;
    use proptest::prelude::*;

    type Q = SVector<f64, 7>;

    fn q_within(robot: &Robot7) -> impl Strategy<Value = Q> {
        let (lo, hi) = (*robot.lower(), *robot.upper());
        proptest::collection::vec(0.0..1.0f64, 7)
            .prop_map(move |u| Q::from_fn(|i, _| lo[i] + u[i] * (hi[i] - lo[i])))
    }

    #[test]
    fn flange_at_zero_configuration() {
        let kuka = kuka_lbr_med7_r800();
        let mut d = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q::zeros(), &mut d);
        assert!((d.tcp.translation - Vector3::new(0.0, 0.0, 1.266)).norm() < 1e-15);
        assert!((d.tcp.rotation - Matrix3::identity()).abs().max() < 1e-15);
    }

    #[test]
    fn joint_axes_at_zero_configuration() {
        let kuka = kuka_lbr_med7_r800();
        let mut d = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q::zeros(), &mut d);
        let expected = [
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
        ];
        for (i, z) in expected.iter().enumerate() {
            let axis: Vector3<f64> = d.jacobian.fixed_view::<3, 1>(3, i).into_owned();
            assert!((axis - z).norm() < 1e-15, "joint {}: {axis:?}", i + 1);
        }
        // A4 about -y at the elbow (z = 0.74) moves the flange (z = 1.266) along -x... sign check:
        // omega = -y, r = (0, 0, 0.526) -> v = omega x r = (-0.526, 0, 0).
        assert!((d.jacobian[(0, 3)] + 0.526).abs() < 1e-15);
    }

    #[test]
    fn express_in_rotates_both_blocks() {
        let kuka = kuka_lbr_med7_r800();
        let mut d = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q::from_element(0.3), &mut d);
        let r = so3::exp(&Vector3::new(0.2, -0.5, 1.0));
        let jm = express_in(&r, &d.jacobian);
        let qd = Q::from_fn(|i, _| (i as f64) - 3.0);
        let twist = d.jacobian * qd;
        let twist_m = jm * qd;
        assert!((r * twist_m.fixed_rows::<3>(0) - twist.fixed_rows::<3>(0)).norm() < 1e-12);
        assert!((r * twist_m.fixed_rows::<3>(3) - twist.fixed_rows::<3>(3)).norm() < 1e-12);
    }

    #[test]
    fn conditioning_detects_the_stretched_singularity() {
        let kuka = kuka_lbr_med7_r800();
        let mut d = KinematicsData::new(&kuka);
        kuka.fk_jacobian(&Q::zeros(), &mut d);
        assert!(conditioning(&d.jacobian).sigma_min < 1e-12);
        let q = Q::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        kuka.fk_jacobian(&q, &mut d);
        let c = conditioning(&d.jacobian);
        assert!(c.sigma_min > 1e-2 && c.manipulability > 0.0);
    }

    #[test]
    fn conditioning_resolves_small_singular_values() {
        // J = U diag(s) V' with known singular values down to 1e-10: through eig(J J^T) the
        // smallest would be lost (1e-20 is below the rounding of entries of order 1).
        let u = crate::so3::exp(&nalgebra::Vector3::new(0.3, -0.5, 0.2));
        let v = crate::so3::exp(&nalgebra::Vector3::new(-0.1, 0.7, 0.4));
        let s = [2.0, 1.0, 0.5, 1e-3, 1e-6, 1e-10];
        let mut uu = SMatrix::<f64, 6, 6>::zeros();
        uu.fixed_view_mut::<3, 3>(0, 0).copy_from(&u);
        uu.fixed_view_mut::<3, 3>(3, 3).copy_from(&v);
        let mut vv = SMatrix::<f64, 7, 7>::identity();
        vv.fixed_view_mut::<3, 3>(1, 1).copy_from(&v.transpose());
        let mut sd = SMatrix::<f64, 6, 7>::zeros();
        for (k, &x) in s.iter().enumerate() {
            sd[(k, k)] = x;
        }
        let j = uu * sd * vv.transpose();
        let c = conditioning(&j);
        assert!(
            (c.sigma_min / 1e-10 - 1.0).abs() < 1e-4,
            "sigma_min {}",
            c.sigma_min
        );
        assert!((c.sigma_max - 2.0).abs() < 1e-12);
        let prod: f64 = s.iter().product();
        assert!((c.manipulability / prod - 1.0).abs() < 1e-4);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn jacobian_matches_central_differences(q in q_within(&kuka_lbr_med7_r800())) {
            let kuka = kuka_lbr_med7_r800();
            let mut d = KinematicsData::new(&kuka);
            let (mut dp, mut dm) = (d.clone(), d.clone());
            kuka.fk_jacobian(&q, &mut d);
            let h = 1e-5;
            for i in 0..7 {
                let mut qp = q;
                qp[i] += h;
                let mut qm = q;
                qm[i] -= h;
                kuka.forward_kinematics(&qp, &mut dp);
                kuka.forward_kinematics(&qm, &mut dm);
                let v = (dp.tcp.translation - dm.tcp.translation) / (2.0 * h);
                let w = so3::log(&(dp.tcp.rotation * dm.tcp.rotation.transpose())) / (2.0 * h);
                let col = d.jacobian.column(i);
                prop_assert!((v - col.fixed_rows::<3>(0)).amax() < 1e-7, "v col {}", i);
                prop_assert!((w - col.fixed_rows::<3>(3)).amax() < 1e-7, "w col {}", i);
            }
        }

        #[test]
        fn rotations_stay_orthonormal(q in q_within(&kuka_lbr_med7_r800())) {
            let kuka = kuka_lbr_med7_r800();
            let mut d = KinematicsData::new(&kuka);
            kuka.forward_kinematics(&q, &mut d);
            for f in d.frames.iter().chain(std::iter::once(&d.tcp)) {
                let r = f.rotation;
                prop_assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-12);
                prop_assert!((r.determinant() - 1.0).abs() < 1e-12);
            }
        }
    }
}

#[cfg(test)]
mod general_twist_tests {
    use super::*;
    use crate::frame::Frame;
    use crate::robot::{kuka_lbr_med7_r800, Joint, Robot};
    use crate::so3::rot_x;

    /// The fast path for 0/+-90 deg twists equals the plain product of link transforms, and so
    /// does the general path for a robot with odd twists and non-zero `a`.
    #[test]
    fn fk_equals_product_of_link_transforms() {
        let kuka = kuka_lbr_med7_r800();
        let odd: [Joint; 7] = std::array::from_fn(|i| Joint {
            alpha: 0.3 * i as f64 - 0.7,
            a: 0.05 * i as f64,
            offset: 0.1,
            ..kuka.dh_joints().unwrap()[i].clone()
        });
        let odd = Robot::new(
            "odd",
            odd,
            *kuka.flange(),
            Frame::from_translation(Vector3::new(0.0, 0.02, 0.1)),
        )
        .unwrap();
        let q = SVector::<f64, 7>::from_fn(|i, _| 0.4 - 0.17 * i as f64);
        for robot in [&kuka, &odd] {
            let mut d = KinematicsData::new(robot);
            robot.forward_kinematics(&q, &mut d);
            let mut t = Frame::identity();
            for (i, j) in robot.dh_joints().unwrap().iter().enumerate() {
                let link = Frame {
                    rotation: rot_x(j.alpha),
                    translation: Vector3::zeros(),
                }
                .compose(&Frame::from_translation(Vector3::new(j.a, 0.0, 0.0)))
                .compose(&Frame {
                    rotation: crate::so3::exp(&(Vector3::z() * (q[i] + j.offset))),
                    translation: Vector3::zeros(),
                })
                .compose(&Frame::from_translation(Vector3::new(0.0, 0.0, j.d)));
                t = t.compose(&link);
                assert!((t.rotation - d.frames[i].rotation).amax() < 1e-14);
                assert!((t.translation - d.frames[i].translation).amax() < 1e-14);
            }
            let tcp = t.compose(robot.flange()).compose(robot.tool());
            assert!((tcp.translation - d.tcp.translation).amax() < 1e-14);
        }
    }
}
