//! One control period as an immutable [`Controller`] (robot, guidance with its fixture, scheme,
//! back-end, [`ControlSettings`]) and a preallocated [`Workspace`] (kinematics data, guidance
//! state, the back-end with its warm state), Pinocchio's Model/Data split:
//! set up once, then [`Controller::step`] every period without allocating (with the
//! Goldfarb-Idnani back-end; Clarabel and OSQP allocate inside their libraries).

use crate::backend::{Backend, Unavailable};
use crate::clock::StepClock;
use crate::scheme::{Scheme, SvfMode};
use crate::settings::ControlSettings;
use ivf_guidance::beta::PoseToTarget;
use ivf_guidance::{Guidance, GuidanceOutput, GuidanceParams, GuidanceState, Target};
use ivf_ik::{IkBackend, SettingsError, StepDiagnostics, StepInput};
use ivf_kinematics::{Frame, KinematicsData, Robot7, Q7};
use ivf_qp::QpProblem;
use nalgebra::Vector3;

/// The controller could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// This build lacks the back-end.
    #[error(transparent)]
    Unavailable(#[from] Unavailable),
    /// The guidance parameters or the fixture are invalid.
    #[error(transparent)]
    Guidance(#[from] ivf_guidance::GuidanceError),
}

/// A step was refused because an input is not finite or out of range; the caller should
/// command zero velocity (hold).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// A component is NaN or infinite.
    #[error("control step input {input}[{index}] = {}: expected a finite number", ivf_kinematics::show(*.value))]
    NotFinite {
        /// `q`, `force` or `torque`.
        input: &'static str,
        /// Component.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A wrench larger than a person can apply (a sensor fault).
    #[error("control step input |{input}| = {}: expected at most {}", ivf_kinematics::show(*.norm), ivf_kinematics::show(*.max))]
    OutOfRange {
        /// `force` or `torque`.
        input: &'static str,
        /// Its norm.
        norm: f64,
        /// The bound.
        max: f64,
    },
}

/// What one control period produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Joint velocities to command (rad/s): finite, within the joint velocity limits and the
    /// hand-guiding TCP speed limits; zero when the back-end failed.
    pub qdot: Q7,
    /// The guidance layer's output after the scheme (the commanded `v`, `omega`, the frame).
    pub guidance: GuidanceOutput,
    /// The back-end's diagnostics.
    pub diagnostics: StepDiagnostics,
    /// The controller's own safety layer.
    pub safety: SafetyReport,
}

/// What the controller's safety layer did at a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyReport {
    /// Factor (<= 1) by which `qdot` was scaled to respect the TCP speed limits (1: untouched,
    /// also when the step held for another reason).
    pub tcp_speed_scale: f64,
    /// The back-end's `qdot` was not finite or over the joint velocity limits, so the robot is
    /// held (zero `qdot`). A correct back-end never triggers it.
    pub held: bool,
    /// The wrench was below the contact gate and `safety.hold_without_contact` is on: zero
    /// `qdot`.
    pub no_contact: bool,
    /// Compute time of the step (us), clock reads included ([`StepClock`]).
    pub compute_us: f64,
    /// The step took longer than `safety.step_deadline_us`.
    pub over_deadline: bool,
}

/// The immutable part of a control loop.
#[derive(Clone, Debug)]
pub struct Controller {
    robot: Robot7,
    guidance: Guidance,
    scheme: Scheme,
    settings: ControlSettings,
    backend: Backend,
    /// Times each step (`SafetyReport::compute_us`).
    clock: StepClock,
}

/// The mutable part of a control loop, preallocated by [`Controller::workspace`].
pub struct Workspace {
    /// FK and Jacobian at `kin_q` (read it; [`Controller::kinematics`] and the step write it).
    pub kin: KinematicsData<7>,
    /// The joint positions `kin` was computed at (NaN before the first evaluation).
    kin_q: Q7,
    /// The guidance frame of the last step.
    pub guidance: GuidanceState,
    backend: Box<dyn IkBackend>,
}

impl Workspace {
    /// The QP of the last step, for QP back-ends.
    pub fn last_problem(&self) -> Option<&QpProblem<7, 6>> {
        self.backend.last_problem()
    }

    /// The name of the solver behind the back-end.
    pub fn solver_name(&self) -> &'static str {
        self.backend.name()
    }

    /// Start a new run: guidance frame and every warm-start state forgotten.
    pub fn reset(&mut self) {
        self.kin_q = Q7::from_element(f64::NAN);
        self.guidance = GuidanceState::default();
        self.backend.reset();
    }
}

/// Largest operator force accepted (N): a person pushes with at most a few hundred newtons; a
/// larger reading is a sensor fault. (ours)
pub const MAX_FORCE: f64 = 1e4;
/// Largest operator torque accepted (N m). (ours)
pub const MAX_TORQUE: f64 = 1e3;

fn check_range(input: &'static str, norm: f64, max: f64) -> Result<(), StepError> {
    if norm <= max {
        Ok(())
    } else {
        Err(StepError::OutOfRange { input, norm, max })
    }
}

fn check_finite(input: &'static str, v: &[f64]) -> Result<(), StepError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StepError::NotFinite {
            input,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// The TCP pose FK(q0) of a run that starts at `q0`: its translation is the fixture's start
/// `p_i`, and experiments place their targets relative to it.
pub fn start_pose(robot: &Robot7, q0: &Q7) -> Frame {
    let mut kin = KinematicsData::new(robot);
    robot.forward_kinematics(q0, &mut kin);
    kin.tcp
}

impl Controller {
    /// Set up a controller; `settings` are validated and the back-end must be in this build.
    pub fn new(
        robot: &Robot7,
        guidance: Guidance,
        scheme: Scheme,
        backend: Backend,
        settings: ControlSettings,
    ) -> Result<Self, ControlError> {
        settings.validate()?;
        backend.require()?;
        Ok(Self {
            robot: robot.clone(),
            guidance,
            scheme,
            settings,
            backend,
            clock: StepClock::new(),
        })
    }

    /// A controller whose fixture is created with the TCP at `start` (`p_i`; for a run from a
    /// start configuration, [`start_pose`]) toward `target`.
    pub fn for_fixture(
        robot: &Robot7,
        params: GuidanceParams,
        start: &Vector3<f64>,
        target: Target,
        scheme: Scheme,
        backend: Backend,
        settings: ControlSettings,
    ) -> Result<Self, ControlError> {
        let guidance = Guidance::new(params, start, target)?;
        Self::new(robot, guidance, scheme, backend, settings)
    }

    /// A fresh workspace for this controller (allocates; call once per run).
    pub fn workspace(&self) -> Workspace {
        self.workspace_around(self.build_backend(false))
    }

    /// A fresh workspace whose back-end also times its solve on its own
    /// (`StepDiagnostics::solve_time`): for a step read by a person (`ivf step`), not the loop.
    pub fn timed_workspace(&self) -> Workspace {
        self.workspace_around(self.build_backend(true))
    }

    /// A fresh workspace whose back-end is wrapped by `wrap` (fault injection, `ivf stress`).
    #[cfg(feature = "fault-injection")]
    pub fn workspace_wrapping(
        &self,
        wrap: impl FnOnce(Box<dyn IkBackend>) -> Box<dyn IkBackend>,
    ) -> Workspace {
        self.workspace_around(wrap(self.build_backend(false)))
    }

    fn build_backend(&self, time_solve: bool) -> Box<dyn IkBackend> {
        self.backend
            .build(
                &self.robot,
                self.settings.backend_settings(),
                &self.settings.solver,
                time_solve,
            )
            .unwrap_or_else(|e| panic!("checked by Controller::new: {e}"))
    }

    fn workspace_around(&self, backend: Box<dyn IkBackend>) -> Workspace {
        Workspace {
            kin: KinematicsData::new(&self.robot),
            kin_q: Q7::from_element(f64::NAN),
            guidance: GuidanceState::default(),
            backend,
        }
    }

    /// One control period at joint positions `q` under the operator's `force` (N) and `torque`
    /// (N m), both in the base frame, with S-VF's mode as the operator has switched it (the
    /// other schemes ignore it): FK and Jacobian, guidance (eq. 1-5), the scheme, the back-end,
    /// the safety layer. On error nothing was computed and the caller should command zero
    /// velocity.
    pub fn step(
        &self,
        ws: &mut Workspace,
        q: &Q7,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        svf_mode: SvfMode,
    ) -> Result<ControlOutput, StepError> {
        let t0 = self.clock.now();
        check_finite("q", q.as_slice())?;
        check_finite("force", force.as_slice())?;
        check_finite("torque", torque.as_slice())?;
        check_range("force", force.norm(), MAX_FORCE)?;
        check_range("torque", torque.norm(), MAX_TORQUE)?;
        self.update_kinematics(ws, q);
        // One SO(3) log at this pose: the guidance's g and the beta term read the same one.
        let pose = PoseToTarget::new(q, &ws.kin, &self.guidance.fixture.target);
        let mut out = self
            .guidance
            .evaluate_at(&mut ws.guidance, &pose, force, torque);
        self.scheme
            .apply(&mut out, &self.guidance.params, svf_mode, force, torque);
        // The contact gate, once: the beta term acts only in contact, and the hold reads it.
        let in_contact = self.settings.safety.in_contact(force, torque);
        let s = ws.backend.step(&StepInput {
            pose: &pose,
            guidance: &out,
            in_contact,
            beta_enabled: self.scheme.beta_enabled(),
        });
        let no_contact = self.settings.safety.hold_without_contact && !in_contact;
        let (qdot, tcp_speed_scale, held) = if no_contact {
            (Q7::zeros(), 1.0, false)
        } else {
            self.limit(&ws.kin, s.qdot)
        };
        let compute_us = self.clock.nanos_since(t0) as f64 * 1e-3;
        Ok(ControlOutput {
            qdot,
            guidance: out,
            diagnostics: s.diagnostics,
            safety: SafetyReport {
                tcp_speed_scale,
                held,
                no_contact,
                compute_us,
                over_deadline: compute_us > self.settings.safety.step_deadline_us,
            },
        })
    }

    /// The beta term (eq. 9-14: its gradient, its Hessian, its weight) of the step that produced
    /// `out` at `q` under `force` and `torque`, built from the same inputs the back-end read:
    /// what a benchmark or an analysis needs of a step's inside, without building a step of its
    /// own. Allocation-free after the workspace's first use; not part of the control loop.
    pub fn beta_term_of(
        &self,
        ws: &mut Workspace,
        q: &Q7,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &ControlOutput,
        scratch: &mut KinematicsData<7>,
    ) -> ivf_ik::beta_term::BetaTerm {
        self.update_kinematics(ws, q);
        let pose = PoseToTarget::new(q, &ws.kin, &self.guidance.fixture.target);
        let input = StepInput {
            pose: &pose,
            guidance: &out.guidance,
            in_contact: self.settings.safety.in_contact(force, torque),
            beta_enabled: self.scheme.beta_enabled(),
        };
        ivf_ik::beta_term::evaluate(
            &self.settings.backend_settings(),
            &self.robot,
            &input,
            scratch,
        )
    }

    /// The last line of defence after the back-end: hold on a non-finite or over-limit `qdot`,
    /// then scale uniformly (direction kept) into the TCP speed limits.
    fn limit(&self, kin: &KinematicsData<7>, qdot: Q7) -> (Q7, f64, bool) {
        if !ivf_ik::safety::within_velocity_limits(&self.robot, &qdot) {
            return (Q7::zeros(), 1.0, true);
        }
        let twist = kin.jacobian * qdot;
        let v = twist.fixed_rows::<3>(0).norm();
        let w = twist.fixed_rows::<3>(3).norm();
        let safety = &self.settings.safety;
        let mut scale = 1.0f64;
        if v > safety.tcp_speed_limit {
            scale = scale.min(safety.tcp_speed_limit / v);
        }
        if w > safety.tcp_angular_speed_limit {
            scale = scale.min(safety.tcp_angular_speed_limit / w);
        }
        (qdot * scale, scale, false)
    }

    /// FK and Jacobian at `q` in the workspace, computed only when `q` differs from the last
    /// evaluation's (so a caller that needs the pose before the step, as the simulated
    /// operator does, costs no second FK).
    pub fn kinematics<'w>(&self, ws: &'w mut Workspace, q: &Q7) -> &'w KinematicsData<7> {
        self.update_kinematics(ws, q);
        &ws.kin
    }

    fn update_kinematics(&self, ws: &mut Workspace, q: &Q7) {
        if ws.kin_q != *q {
            self.robot.fk_jacobian(q, &mut ws.kin);
            ws.kin_q = *q;
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot7 {
        &self.robot
    }
    /// The guidance layer (parameters and fixture).
    pub fn guidance(&self) -> &Guidance {
        &self.guidance
    }
    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }
    /// The settings.
    pub fn settings(&self) -> &ControlSettings {
        &self.settings
    }
    /// The back-end.
    pub fn backend(&self) -> Backend {
        self.backend
    }
    /// The clock that times each step, for callers that time their own part of a period on the
    /// same scale (the trial's FK, the latency harness).
    pub fn clock(&self) -> &StepClock {
        &self.clock
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;

    fn controller(backend: Backend) -> Controller {
        let robot = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let mut kin = KinematicsData::new(&robot);
        robot.forward_kinematics(&q, &mut kin);
        let p = kin.tcp.translation;
        let target = Target {
            position: p + Vector3::new(0.2, 0.1, -0.1),
            rotation: ivf_kinematics::so3::exp(&Vector3::new(0.3, -0.4, 0.2)) * kin.tcp.rotation,
        };
        let g = Guidance::new(GuidanceParams::default(), &p, target).unwrap();
        Controller::new(&robot, g, Scheme::Ivf, backend, ControlSettings::default()).unwrap()
    }

    /// The same controller with other IK settings.
    fn with_settings(c: &Controller, safety: crate::SafetySettings) -> Controller {
        let mut settings = ControlSettings {
            safety,
            ..Default::default()
        };
        // The beta term's bound may not exceed the TCP speed limit.
        settings.beta.xdot_dmax = settings.beta.xdot_dmax.min(settings.safety.tcp_speed_limit);
        with_control(c, settings)
    }

    /// The same controller with other control settings.
    fn with_control(c: &Controller, settings: ControlSettings) -> Controller {
        Controller::new(
            c.robot(),
            c.guidance().clone(),
            c.scheme(),
            c.backend(),
            settings,
        )
        .unwrap()
    }

    #[test]
    fn non_finite_inputs_are_refused_by_name() {
        let c = controller(Backend::QP_GOLDFARB_IDNANI);
        let mut ws = c.workspace();
        let mut q = Q7::zeros();
        q[4] = f64::NAN;
        let e = c
            .step(
                &mut ws,
                &q,
                &Vector3::zeros(),
                &Vector3::zeros(),
                SvfMode::Translate,
            )
            .unwrap_err();
        assert!(
            matches!(
                e,
                StepError::NotFinite {
                    input: "q",
                    index: 4,
                    ..
                }
            ),
            "{e}"
        );
        let f = Vector3::new(0.0, f64::INFINITY, 0.0);
        let e = c
            .step(
                &mut ws,
                &Q7::zeros(),
                &Vector3::zeros(),
                &f,
                SvfMode::Translate,
            )
            .unwrap_err();
        assert!(
            matches!(
                e,
                StepError::NotFinite {
                    input: "torque",
                    index: 1,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("torque[1] = inf"), "{e}");
        let e = c
            .step(
                &mut ws,
                &Q7::zeros(),
                &Vector3::new(1e12, 0.0, 0.0),
                &Vector3::zeros(),
                SvfMode::Translate,
            )
            .unwrap_err();
        assert!(
            matches!(e, StepError::OutOfRange { input: "force", .. }),
            "{e}"
        );
    }

    #[test]
    fn the_tcp_speed_limits_scale_qdot_keeping_its_direction() {
        let slow = crate::SafetySettings {
            tcp_speed_limit: 0.01,
            tcp_angular_speed_limit: 0.02,
            ..Default::default()
        };
        // One beta-term bound for all: it may not exceed the slowest limit.
        let mut common = ControlSettings::default();
        common.beta.xdot_dmax = 0.01;
        let at = |safety: crate::SafetySettings| ControlSettings {
            safety,
            ..common.clone()
        };
        let base = with_control(&controller(Backend::QP_GOLDFARB_IDNANI), common.clone());
        let limited = with_control(&base, at(slow.clone()));
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let (f, tau) = (Vector3::new(15.0, 5.0, -4.0), Vector3::new(0.5, 0.0, 0.8));
        let free = base
            .step(&mut base.workspace(), &q, &f, &tau, SvfMode::Translate)
            .unwrap();
        let mut ws = limited.workspace();
        let lim = limited
            .step(&mut ws, &q, &f, &tau, SvfMode::Translate)
            .unwrap();
        let s = lim.safety.tcp_speed_scale;
        assert!(s < 1.0 && (lim.qdot - free.qdot * s).amax() < 1e-12, "{s}");
        let twist = ws.kin.jacobian * lim.qdot;
        let (v, w) = (
            twist.fixed_rows::<3>(0).norm(),
            twist.fixed_rows::<3>(3).norm(),
        );
        assert!(
            v <= 0.01 * (1.0 + 1e-9) && w <= 0.02 * (1.0 + 1e-9),
            "{v} {w}"
        );
        assert!(
            (v - 0.01).abs() < 1e-9 || (w - 0.02).abs() < 1e-9,
            "one limit is reached"
        );
        assert_eq!(
            free.safety.tcp_speed_scale, 1.0,
            "the defaults leave a 20 N push alone"
        );
        assert!(!lim.safety.held && lim.safety.compute_us > 0.0);
        // Each limit alone: the scale brings that speed onto its limit.
        let free_twist = ws.kin.jacobian * free.qdot;
        let (v0, w0) = (
            free_twist.fixed_rows::<3>(0).norm(),
            free_twist.fixed_rows::<3>(3).norm(),
        );
        for (lin, ang, want) in [
            (0.25, w0 / 2.0, 0.5),
            (v0 / 4.0, std::f64::consts::PI, 0.25),
        ] {
            let one = with_control(
                &base,
                at(crate::SafetySettings {
                    tcp_speed_limit: lin,
                    tcp_angular_speed_limit: ang,
                    ..Default::default()
                }),
            );
            let o = one
                .step(&mut one.workspace(), &q, &f, &tau, SvfMode::Translate)
                .unwrap();
            let scale = o.safety.tcp_speed_scale;
            assert!((scale - want).abs() < 1e-12, "{lin} {ang}: {scale}");
            assert!((o.qdot - free.qdot * want).amax() < 1e-12);
        }
        assert_eq!(limited.settings().safety, slow);
    }

    #[test]
    fn a_step_over_its_deadline_is_reported() {
        let c = controller(Backend::QP_GOLDFARB_IDNANI);
        let tight = with_settings(
            &c,
            crate::SafetySettings {
                step_deadline_us: 1e-6, // no step takes a picosecond
                ..Default::default()
            },
        );
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let (f, tau) = (Vector3::new(5.0, 0.0, 0.0), Vector3::zeros());
        assert!(
            tight
                .step(&mut tight.workspace(), &q, &f, &tau, SvfMode::Translate)
                .unwrap()
                .safety
                .over_deadline
        );
        // compute_us is in microseconds: the step's own interval lies inside one measured
        // around it (the slack covers the two clocks' calibration, not the step's speed).
        let mut ws = c.workspace();
        let outer = std::time::Instant::now();
        let o = c.step(&mut ws, &q, &f, &tau, SvfMode::Translate).unwrap();
        let outer_us = outer.elapsed().as_secs_f64() * 1e6;
        assert!(o.safety.compute_us > 0.0, "{}", o.safety.compute_us);
        assert!(
            o.safety.compute_us <= outer_us * 1.05 + 0.5,
            "compute_us {} outside the {outer_us} us around the step",
            o.safety.compute_us
        );
        assert!(!o.safety.over_deadline);
    }

    #[test]
    fn the_workspace_shows_the_last_qp_and_the_solver() {
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let (f, tau) = (Vector3::new(5.0, 2.0, -1.0), Vector3::new(0.1, 0.0, 0.2));
        let c = controller(Backend::QP_GOLDFARB_IDNANI);
        let mut ws = c.workspace();
        assert_eq!(ws.solver_name(), "goldfarb-idnani");
        let o = c.step(&mut ws, &q, &f, &tau, SvfMode::Translate).unwrap();
        let qp = ws.last_problem().expect("a QP back-end keeps its problem");
        // The problem the step solved: its rows at the step's qdot (before the safety layer,
        // which left this qdot untouched) meet the equality rows.
        assert_eq!(o.safety.tcp_speed_scale, 1.0);
        let t = qp.a * o.qdot;
        for i in [0, 3, 4, 5] {
            assert!(
                (t[i] - qp.l[i]).abs() < 1e-9 && qp.l[i] == qp.u[i],
                "row {i}"
            );
        }
        let c = controller(Backend::CLASSICAL);
        let mut ws = c.workspace();
        assert_eq!(ws.solver_name(), "classical");
        c.step(&mut ws, &q, &f, &tau, SvfMode::Translate).unwrap();
        assert!(ws.last_problem().is_none());
    }

    #[test]
    fn the_start_pose_is_the_fk_of_q0() {
        let robot = kuka_lbr_med7_r800();
        let q0 = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let mut kin = KinematicsData::new(&robot);
        robot.forward_kinematics(&q0, &mut kin);
        let p = start_pose(&robot, &q0);
        assert_eq!(p, kin.tcp);
        assert!(p.translation.norm() > 0.1);
    }

    #[test]
    fn the_beta_term_of_a_step_is_the_one_its_back_end_used() {
        let c = controller(Backend::QP_GOLDFARB_IDNANI);
        let mut ws = c.workspace();
        let mut scratch = KinematicsData::new(c.robot());
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        for (f, tau) in [
            (Vector3::new(5.0, 0.0, 0.0), Vector3::zeros()),
            (Vector3::new(0.1, 0.0, 0.0), Vector3::zeros()),
        ] {
            let o = c.step(&mut ws, &q, &f, &tau, SvfMode::Translate).unwrap();
            let term = c.beta_term_of(&mut ws, &q, &f, &tau, &o, &mut scratch);
            assert_eq!(term.state, o.diagnostics.beta_term, "{f:?}");
            assert_eq!(term.beta, o.diagnostics.beta_before);
            // In contact the term acts and moves the joints; below the gate it does not.
            let active = term.state == ivf_ik::BetaTermState::Active;
            assert_eq!(active, f.norm() > 1.0, "{:?}", term.state);
            assert_eq!(active, term.grad.norm() > 0.0 && term.weight > 0.0);
        }
    }

    #[test]
    fn below_the_contact_gate_the_arm_is_held() {
        let c = controller(Backend::QP_GOLDFARB_IDNANI);
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        // 0.2 N and 0.02 N m: below the gate (0.3 N, 0.03 N m), but the fixture alone would move.
        let (f, tau) = (Vector3::new(0.2, 0.0, 0.0), Vector3::new(0.0, 0.02, 0.0));
        let o = c
            .step(&mut c.workspace(), &q, &f, &tau, SvfMode::Translate)
            .unwrap();
        assert!(o.safety.no_contact && o.qdot == Q7::zeros());
        let free = with_settings(
            &c,
            crate::SafetySettings {
                hold_without_contact: false,
                ..Default::default()
            },
        );
        let o = free
            .step(&mut free.workspace(), &q, &f, &tau, SvfMode::Translate)
            .unwrap();
        assert!(!o.safety.no_contact && o.qdot.amax() > 1e-6, "{:?}", o.qdot);
    }

    #[test]
    fn kinematics_are_evaluated_at_the_step_q() {
        let c = controller(Backend::CLASSICAL);
        let robot = kuka_lbr_med7_r800();
        let mut ws = c.workspace();
        let q1 = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let q2 = q1 + Q7::from_element(0.01);
        let tcp1 = c.kinematics(&mut ws, &q1).tcp;
        let mut at_q1 = KinematicsData::new(&robot);
        robot.fk_jacobian(&q1, &mut at_q1);
        assert_eq!(tcp1, at_q1.tcp);
        assert_eq!(c.kinematics(&mut ws, &q1).jacobian, at_q1.jacobian);
        // A step at another q must not reuse the pose of q1.
        c.step(
            &mut ws,
            &q2,
            &Vector3::zeros(),
            &Vector3::zeros(),
            SvfMode::Translate,
        )
        .unwrap();
        let mut reference = KinematicsData::new(&robot);
        robot.fk_jacobian(&q2, &mut reference);
        assert_eq!(ws.kin.tcp, reference.tcp);
        assert_eq!(ws.kin.jacobian, reference.jacobian);
        assert_ne!(ws.kin.tcp, tcp1);
    }

    #[test]
    fn reset_makes_the_next_step_equal_to_a_fresh_workspace() {
        for backend in [Backend::QP_GOLDFARB_IDNANI, Backend::QP_CLARABEL] {
            let c = controller(backend);
            let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
            let (f, tau) = (Vector3::new(5.0, 2.0, -1.0), Vector3::new(0.1, 0.0, 0.2));
            let mut fresh = c.workspace();
            let first = c
                .step(&mut fresh, &q, &f, &tau, SvfMode::Translate)
                .unwrap();
            let mut used = c.workspace();
            let mut qq = q;
            for _ in 0..50 {
                qq += c
                    .step(&mut used, &qq, &f, &tau, SvfMode::Translate)
                    .unwrap()
                    .qdot
                    * 1e-3;
            }
            used.reset();
            let again = c.step(&mut used, &q, &f, &tau, SvfMode::Translate).unwrap();
            assert_eq!(again.qdot, first.qdot, "{backend}");
            assert_eq!(again.diagnostics.iterations, first.diagnostics.iterations);
        }
    }
}
