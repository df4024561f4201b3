//! The I-VF guidance layer (Shao & Ficuciello, eq. 1-5 and 8-9): it turns a TCP pose, a target
//! and an operator wrench into the fixture's Cartesian velocity, and evaluates the intuition
//! factor beta with its gradient and Hessian.
//!
//! One concept per module: [`cone`] (fixture and guidance frame, eq. 1), [`force`] (eq. 2-3),
//! [`admittance`] (eq. 4), [`damping`] (eq. 5), [`beta`] (eq. 8-9), [`params`], [`options`] (option names).
//! Conventions: `docs/ivf-math.md`.

pub mod admittance;
pub mod beta;
pub mod cone;
pub mod damping;
pub mod force;
pub mod options;
pub mod params;

pub use beta::{BetaGradient, BetaUndefined, BetaValue, GradientMethod, HessianMethod, Target};
pub use cone::{Cone, ConeError, GuidanceFrame};
pub use force::RegulatedForce;
pub use params::{CpRule, GuidanceParams, ParamError, SvfRotate};

use ivf_kinematics::Frame;
use nalgebra::{Vector3, Vector6};

/// A virtual fixture: the cone created at the start position, and the target pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixture {
    /// The translational cone, eq. (1).
    pub cone: Cone,
    /// The target pose.
    pub target: Target,
}

impl Fixture {
    /// The fixture created with the TCP at `start` (`p_i`).
    pub fn new(
        start: &Vector3<f64>,
        target: Target,
        params: &GuidanceParams,
    ) -> Result<Self, ConeError> {
        Ok(Self {
            cone: Cone::new(start, &target.position, params.cone_half_angle())?,
            target,
        })
    }
}

/// Everything the guidance layer computes at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidanceOutput {
    /// Guidance frame and cone geometry, eq. (1).
    pub frame: GuidanceFrame,
    /// `c_a`, `c_p`, `f_r`, eq. (2)-(3).
    pub force: RegulatedForce,
    /// Translational damping from the ellipsoid, eq. (5) (N s/m).
    pub damping: f64,
    /// Linear velocity `v = f_r / d` (m/s, base frame).
    pub v: Vector3<f64>,
    /// Preferred rotation direction `g = theta u` (rad, base frame).
    pub g: Vector3<f64>,
    /// Angular velocity from eq. (4) (rad/s, base frame).
    pub omega: Vector3<f64>,
}

impl GuidanceOutput {
    /// `xdot_vf = [v; omega]` in base coordinates.
    pub fn xdot_vf(&self) -> Vector6<f64> {
        Vector6::new(
            self.v.x,
            self.v.y,
            self.v.z,
            self.omega.x,
            self.omega.y,
            self.omega.z,
        )
    }
}

/// The guidance layer: parameters and fixture, immutable during a run.
#[derive(Clone, Debug)]
pub struct Guidance {
    /// Parameters (validated).
    pub params: GuidanceParams,
    /// The fixture.
    pub fixture: Fixture,
}

/// Per-run state of the guidance layer: the last guidance frame, kept so that the frame never
/// flips where eq. (1) is undefined or turns fast.
#[derive(Clone, Copy, Debug, Default)]
pub struct GuidanceState {
    /// The previous step's frame.
    pub previous: Option<GuidanceFrame>,
}

impl Guidance {
    /// Validate `params` and create the fixture at `start`.
    pub fn new(
        params: GuidanceParams,
        start: &Vector3<f64>,
        target: Target,
    ) -> Result<Self, GuidanceError> {
        params.validate()?;
        check_fixture(start, &target)?;
        let fixture = Fixture::new(start, target, &params)?;
        Ok(Self { params, fixture })
    }

    /// Guidance frame only (eq. 1), updating `state`.
    pub fn frame(&self, state: &mut GuidanceState, p_e: &Vector3<f64>) -> GuidanceFrame {
        let f = GuidanceFrame::evaluate(
            &self.fixture.cone,
            p_e,
            state.previous.as_ref(),
            self.params.axis_hold_radius,
        );
        state.previous = Some(f);
        f
    }

    /// Eq. (1)-(5) at the TCP pose for the operator's force `f_u` and torque `tau` (base frame).
    /// Finite for any finite input.
    pub fn evaluate(
        &self,
        state: &mut GuidanceState,
        tcp: &Frame,
        f_u: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> GuidanceOutput {
        let log = admittance::orientation_log(&tcp.rotation, &self.fixture.target.rotation);
        self.evaluate_with_log(state, tcp, &log, f_u, tau)
    }

    /// [`Guidance::evaluate`] at `pose`'s TCP, taking `g` from its SO(3) log when `pose` looks
    /// toward this fixture's target (the control step's one log; otherwise a log of its own).
    pub fn evaluate_at(
        &self,
        state: &mut GuidanceState,
        pose: &beta::PoseToTarget<'_>,
        f_u: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> GuidanceOutput {
        if *pose.target() == self.fixture.target {
            self.evaluate_with_log(state, pose.tcp(), pose.log(), f_u, tau)
        } else {
            self.evaluate(state, pose.tcp(), f_u, tau)
        }
    }

    #[inline]
    fn evaluate_with_log(
        &self,
        state: &mut GuidanceState,
        tcp: &Frame,
        log: &ivf_kinematics::so3::LogResult,
        f_u: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> GuidanceOutput {
        let p = &self.params;
        let frame = self.frame(state, &tcp.translation);
        let force = force::regulate(&frame, f_u, p.eps_r, p.cp_rule);
        let damping = damping::ellipsoid_damping(&frame, &force.f_r, p.d_min, p.d_mid(), p.d_max);
        let g = log.phi;
        let omega = admittance::rotational_admittance(&g, tau, p.c, p.c_tau, p.theta_reg);
        GuidanceOutput {
            frame,
            force,
            damping,
            v: force.f_r / damping,
            g,
            omega,
        }
    }
}

/// The guidance layer could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The cone is undefined.
    #[error(transparent)]
    Cone(#[from] ConeError),
    /// The start or the target is not a usable pose.
    #[error("fixture {what} = {value}: expected {expected}")]
    Fixture {
        /// `start`, `target position` or `target rotation`.
        what: &'static str,
        /// The offending value.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
}

/// Largest distance of a fixture point from the base (m): far beyond any arm's reach, small
/// enough that no product of coordinates overflows.
pub const MAX_FIXTURE_DISTANCE: f64 = 100.0;

fn check_fixture(start: &Vector3<f64>, target: &Target) -> Result<(), GuidanceError> {
    for (what, p) in [("start", start), ("target position", &target.position)] {
        if !(p.iter().all(|x| x.is_finite()) && p.norm() <= MAX_FIXTURE_DISTANCE) {
            return Err(GuidanceError::Fixture {
                what,
                value: format!("[{:e}, {:e}, {:e}]", p.x, p.y, p.z),
                expected: "a finite point within 100 m of the base",
            });
        }
    }
    let r = &target.rotation;
    let err = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
    if !(err <= 1e-9 && (r.determinant() - 1.0).abs() <= 1e-9) {
        return Err(GuidanceError::Fixture {
            what: "target rotation",
            value: if err.is_finite() {
                format!("a matrix with |R'R - I| = {err:e}")
            } else {
                "a matrix with entries that are not finite numbers".into()
            },
            expected: "a rotation (a rotation vector of moderate norm)",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::so3;
    use nalgebra::Matrix3;

    #[test]
    fn extreme_fixtures_are_refused_by_name() {
        let p = GuidanceParams::default();
        let t = |pos: Vector3<f64>, rv: Vector3<f64>| Target::from_rotation_vector(pos, rv);
        let ok = t(Vector3::new(0.5, 0.0, 0.5), Vector3::new(0.0, 0.3, 0.0));
        let far = Vector3::new(1.7e308, 0.0, 0.0);
        let e = Guidance::new(p.clone(), &far, ok).unwrap_err();
        assert!(
            matches!(e, GuidanceError::Fixture { what: "start", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("1.7e308"), "{e}");
        let e = Guidance::new(p.clone(), &Vector3::zeros(), t(far, Vector3::zeros())).unwrap_err();
        assert!(
            matches!(
                e,
                GuidanceError::Fixture {
                    what: "target position",
                    ..
                }
            ),
            "{e}"
        );
        let huge = t(Vector3::new(0.5, 0.0, 0.5), Vector3::new(1e155, 0.0, 0.0));
        let e = Guidance::new(p.clone(), &Vector3::zeros(), huge).unwrap_err();
        assert!(
            matches!(
                e,
                GuidanceError::Fixture {
                    what: "target rotation",
                    ..
                }
            ),
            "{e}"
        );
        assert!(Guidance::new(p, &Vector3::zeros(), ok).is_ok());
    }

    fn guidance(rule: CpRule) -> Guidance {
        let params = GuidanceParams {
            cp_rule: rule,
            ..Default::default()
        };
        let target =
            Target::from_rotation_vector(Vector3::new(0.5, 0.2, 0.3), Vector3::new(0.2, 0.4, -0.3));
        Guidance::new(params, &Vector3::new(0.4, -0.1, 0.6), target).unwrap()
    }

    fn tcp_at(p: Vector3<f64>) -> Frame {
        Frame {
            rotation: Matrix3::identity(),
            translation: p,
        }
    }

    #[test]
    fn no_outward_velocity_at_the_boundary_for_outward_force() {
        for rule in [CpRule::Paper, CpRule::Ungated] {
            let gd = guidance(rule);
            let cone = gd.fixture.cone;
            let side = cone.axis.cross(&Vector3::z()).normalize();
            let other = cone.axis.cross(&side);
            for k in 0..200 {
                let s = 0.05 + 0.3 * (k as f64 / 200.0);
                let radius = s * cone.tan_half_angle;
                let ang = k as f64 * 0.37;
                let radial = side * ang.cos() + other * ang.sin();
                for extra in [0.0, 1e-4, 0.01] {
                    let p = cone.apex - cone.axis * s + radial * (radius + extra);
                    let mut st = GuidanceState::default();
                    let f_dir = radial * 2.0 + Vector3::new(0.3, -0.2, 0.1) * (k % 3) as f64;
                    let out = gd.evaluate(&mut st, &tcp_at(p), &(f_dir * 10.0), &Vector3::zeros());
                    assert!(
                        out.frame.delta.dot(&(f_dir)) < 0.0,
                        "force must push outward"
                    );
                    assert!(
                        out.v.dot(&out.frame.delta) >= -1e-15,
                        "outward v at s={s} extra={extra}: {}",
                        out.v.dot(&out.frame.delta)
                    );
                }
            }
        }
    }

    #[test]
    fn degenerate_states_give_finite_output() {
        let gd = guidance(CpRule::Paper);
        let t = gd.fixture.target;
        let cone = gd.fixture.cone;
        let poses = [
            Frame {
                rotation: t.rotation,
                translation: t.position,
            }, // at target
            Frame {
                rotation: Matrix3::identity(),
                translation: cone.apex - cone.axis * 0.1,
            }, // on the axis
            Frame {
                rotation: so3::exp(&Vector3::new(0.0, 0.0, std::f64::consts::PI)) * t.rotation,
                translation: t.position + Vector3::x() * 0.1,
            },
            Frame {
                rotation: t.rotation,
                translation: cone.apex + cone.axis * 0.1,
            }, // behind the apex
        ];
        let wrenches = [
            (Vector3::zeros(), Vector3::zeros()),
            (Vector3::new(5.0, -3.0, 1.0), Vector3::new(0.2, 0.1, -0.4)),
        ];
        for pose in &poses {
            for (f, tau) in &wrenches {
                let mut st = GuidanceState::default();
                for _ in 0..2 {
                    let out = gd.evaluate(&mut st, pose, f, tau);
                    let all = out
                        .xdot_vf()
                        .iter()
                        .chain(out.frame.eta.iter())
                        .chain(out.frame.delta.iter())
                        .copied()
                        .collect::<Vec<_>>();
                    assert!(all.iter().all(|x| x.is_finite()), "{out:?}");
                    assert!(out.damping.is_finite() && out.force.c_a.is_finite());
                }
            }
        }
    }

    #[test]
    fn fig4b_omega_d_grows_and_omega_nd_falls_with_beta() {
        let (c, c_tau) = (0.5, 0.2);
        let eta = Vector3::new(1.0, 0.0, 0.0);
        let mut prev: Option<(f64, f64)> = None;
        for k in 1..90 {
            let b = (k as f64).to_radians();
            let u = Vector3::new(b.cos(), b.sin(), 0.0);
            let g = u * 0.8;
            // 1 N m torque perpendicular to the force (along eta), as aligned with g as possible.
            let tau = (u - eta * u.dot(&eta)).normalize();
            let (wd, wnd) = admittance::split(&g, &tau, c, c_tau, 1e-3);
            let (wd, wnd) = (wd.norm(), wnd.norm());
            assert!((wd - c * b.sin()).abs() < 1e-5 && (wnd - c * c_tau * b.cos()).abs() < 1e-5);
            if let Some((pd, pnd)) = prev {
                assert!(wd > pd && wnd < pnd, "beta {k} deg");
            }
            prev = Some((wd, wnd));
        }
    }

    #[test]
    fn zero_force_gives_zero_velocity() {
        let gd = guidance(CpRule::Paper);
        let mut st = GuidanceState::default();
        let out = gd.evaluate(
            &mut st,
            &tcp_at(Vector3::new(0.45, 0.0, 0.5)),
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        assert_eq!(out.xdot_vf(), Vector6::zeros());
    }

    /// The control step hands the guidance its one log (the beta term's): the output must be
    /// the one from a log of its own, to the bit, and a pose toward another target must not
    /// lend its log.
    #[test]
    fn evaluating_at_a_pose_is_evaluating_at_its_tcp() {
        let gd = guidance(CpRule::Paper);
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let mut kin = ivf_kinematics::KinematicsData::new(&robot);
        let elsewhere =
            Target::from_rotation_vector(gd.fixture.target.position, Vector3::new(0.4, -0.2, 0.1));
        for k in 0..50 {
            let a = k as f64 * 0.37;
            let q = ivf_kinematics::Q7::from_fn(|i, _| (a + i as f64).sin());
            robot.fk_jacobian(&q, &mut kin);
            let f = Vector3::new(1.0, 2.0, 0.5);
            let tau = Vector3::new(0.0, 0.1 * a.cos(), 0.0);
            for target in [&gd.fixture.target, &elsewhere] {
                let pose = beta::PoseToTarget::new(&q, &kin, target);
                let (mut s1, mut s2) = (GuidanceState::default(), GuidanceState::default());
                let at = gd.evaluate_at(&mut s1, &pose, &f, &tau);
                assert_eq!(at, gd.evaluate(&mut s2, &kin.tcp, &f, &tau));
            }
        }
    }
}
