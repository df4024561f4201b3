//! One control period as an immutable [`Controller`] (robot, guidance with its fixture, scheme,
//! IK settings, back-end kind) and a preallocated [`Workspace`] (kinematics data, guidance
//! state, the back-end with its warm state, the S-VF switch), Pinocchio's Model/Data split:
//! set up once, then [`Controller::step`] every period without allocating (with the
//! Goldfarb-Idnani back-end; Clarabel and OSQP allocate inside their libraries).

use crate::backend::{BackendKind, Unavailable};
use crate::scheme::{Scheme, SvfMode};
use ivf_guidance::{Guidance, GuidanceOutput, GuidanceParams, GuidanceState, Target};
use ivf_ik::{IkBackend, IkSettings, SettingsError, StepDiagnostics, StepInput};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use ivf_qp::QpProblem;
use nalgebra::Vector3;

/// The controller could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// An IK setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// This build lacks the back-end.
    #[error(transparent)]
    Unavailable(#[from] Unavailable),
    /// The guidance parameters or the fixture are invalid.
    #[error(transparent)]
    Guidance(#[from] ivf_guidance::GuidanceError),
}

/// A step was refused because an input is not finite; the caller should command zero velocity.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("control step input {input}[{index}] = {value}: expected a finite number")]
pub struct StepError {
    /// `q`, `force` or `torque`.
    pub input: &'static str,
    /// Component.
    pub index: usize,
    /// The value.
    pub value: f64,
}

/// What one control period produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Joint velocities to command (rad/s): finite and within the joint velocity limits.
    pub qdot: Q7,
    /// The guidance layer's output after the scheme (the commanded `v`, `omega`, the frame).
    pub guidance: GuidanceOutput,
    /// The back-end's diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// The immutable part of a control loop.
#[derive(Clone, Debug)]
pub struct Controller {
    robot: Robot7,
    guidance: Guidance,
    scheme: Scheme,
    ik: IkSettings,
    backend: BackendKind,
}

/// The mutable part of a control loop, preallocated by [`Controller::workspace`].
pub struct Workspace {
    /// FK and Jacobian at `kin_q` (read it; [`Controller::kinematics`] and the step write it).
    pub kin: KinematicsData<7>,
    /// The joint positions `kin` was computed at (NaN before the first evaluation).
    kin_q: Q7,
    /// The guidance frame of the last step.
    pub guidance: GuidanceState,
    /// S-VF's mode, switched by the operator (ignored by the other schemes).
    pub svf_mode: SvfMode,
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

    /// Start a new run: guidance frame, S-VF mode and every warm-start state forgotten.
    pub fn reset(&mut self) {
        self.kin_q = Q7::from_element(f64::NAN);
        self.guidance = GuidanceState::default();
        self.svf_mode = SvfMode::default();
        self.backend.reset();
    }
}

fn check_finite(input: &'static str, v: &[f64]) -> Result<(), StepError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StepError {
            input,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

impl Controller {
    /// Set up a controller; `ik` is validated and the back-end must be in this build.
    pub fn new(
        robot: &Robot7,
        guidance: Guidance,
        scheme: Scheme,
        backend: BackendKind,
        ik: IkSettings,
    ) -> Result<Self, ControlError> {
        ik.validate()?;
        if !backend.available() {
            return Err(ControlError::Unavailable(Unavailable {
                backend: backend.name(),
                feature: backend.feature().unwrap_or("?"),
            }));
        }
        Ok(Self {
            robot: robot.clone(),
            guidance,
            scheme,
            ik,
            backend,
        })
    }

    /// A controller whose fixture is created with the TCP at `start` (`p_i`) toward `target`.
    #[allow(clippy::too_many_arguments)]
    pub fn for_fixture(
        robot: &Robot7,
        params: GuidanceParams,
        start: &Vector3<f64>,
        target: Target,
        scheme: Scheme,
        backend: BackendKind,
        ik: IkSettings,
    ) -> Result<Self, ControlError> {
        let guidance = Guidance::new(params, start, target)?;
        Self::new(robot, guidance, scheme, backend, ik)
    }

    /// A fresh workspace for this controller (allocates; call once per run).
    pub fn workspace(&self) -> Workspace {
        let backend = self
            .backend
            .build(&self.robot, self.ik.clone())
            .unwrap_or_else(|e| panic!("checked by Controller::new: {e}"));
        Workspace {
            kin: KinematicsData::new(&self.robot),
            kin_q: Q7::from_element(f64::NAN),
            guidance: GuidanceState::default(),
            svf_mode: SvfMode::default(),
            backend,
        }
    }

    /// One control period at joint positions `q` under the operator's `force` (N) and `torque`
    /// (N m), both in the base frame: FK and Jacobian, guidance (eq. 1-5), the scheme, the
    /// back-end. On error nothing was computed and the caller should command zero velocity.
    pub fn step(
        &self,
        ws: &mut Workspace,
        q: &Q7,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
    ) -> Result<ControlOutput, StepError> {
        check_finite("q", q.as_slice())?;
        check_finite("force", force.as_slice())?;
        check_finite("torque", torque.as_slice())?;
        self.update_kinematics(ws, q);
        let mut out = self
            .guidance
            .evaluate(&mut ws.guidance, &ws.kin.tcp, force, torque);
        self.scheme
            .apply(&mut out, &self.guidance.params, ws.svf_mode, force, torque);
        let s = ws.backend.step(&StepInput {
            q,
            kin: &ws.kin,
            fixture: &self.guidance.fixture,
            guidance: &out,
            force,
            torque,
            beta_enabled: self.scheme.beta_enabled(),
        });
        Ok(ControlOutput {
            qdot: s.qdot,
            guidance: out,
            diagnostics: s.diagnostics,
        })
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
    /// The IK settings.
    pub fn ik_settings(&self) -> &IkSettings {
        &self.ik
    }
    /// The back-end kind.
    pub fn backend(&self) -> BackendKind {
        self.backend
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;

    fn controller(backend: BackendKind) -> Controller {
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
        Controller::new(&robot, g, Scheme::Ivf, backend, IkSettings::default()).unwrap()
    }

    #[test]
    fn non_finite_inputs_are_refused_by_name() {
        let c = controller(BackendKind::QpGoldfarbIdnani);
        let mut ws = c.workspace();
        let mut q = Q7::zeros();
        q[4] = f64::NAN;
        let e = c
            .step(&mut ws, &q, &Vector3::zeros(), &Vector3::zeros())
            .unwrap_err();
        assert_eq!((e.input, e.index), ("q", 4));
        let f = Vector3::new(0.0, f64::INFINITY, 0.0);
        let e = c
            .step(&mut ws, &Q7::zeros(), &Vector3::zeros(), &f)
            .unwrap_err();
        assert_eq!((e.input, e.index), ("torque", 1));
        assert!(e.to_string().contains("torque[1] = inf"), "{e}");
    }

    #[test]
    fn kinematics_are_evaluated_at_the_step_q() {
        let c = controller(BackendKind::Classical);
        let robot = kuka_lbr_med7_r800();
        let mut ws = c.workspace();
        let q1 = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let q2 = q1 + Q7::from_element(0.01);
        let tcp1 = c.kinematics(&mut ws, &q1).tcp;
        // A step at another q must not reuse the pose of q1.
        c.step(&mut ws, &q2, &Vector3::zeros(), &Vector3::zeros())
            .unwrap();
        let mut reference = KinematicsData::new(&robot);
        robot.fk_jacobian(&q2, &mut reference);
        assert_eq!(ws.kin.tcp, reference.tcp);
        assert_eq!(ws.kin.jacobian, reference.jacobian);
        assert_ne!(ws.kin.tcp, tcp1);
    }

    #[test]
    fn reset_makes_the_next_step_equal_to_a_fresh_workspace() {
        for backend in [BackendKind::QpGoldfarbIdnani, BackendKind::QpClarabel] {
            let c = controller(backend);
            let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
            let (f, tau) = (Vector3::new(5.0, 2.0, -1.0), Vector3::new(0.1, 0.0, 0.2));
            let mut fresh = c.workspace();
            let first = c.step(&mut fresh, &q, &f, &tau).unwrap();
            let mut used = c.workspace();
            let mut qq = q;
            for _ in 0..50 {
                qq += c.step(&mut used, &qq, &f, &tau).unwrap().qdot * 1e-3;
            }
            used.svf_mode = SvfMode::Rotate;
            used.reset();
            let again = c.step(&mut used, &q, &f, &tau).unwrap();
            assert_eq!(again.qdot, first.qdot, "{backend}");
            assert_eq!(again.diagnostics.iterations, first.diagnostics.iterations);
            assert_eq!(used.svf_mode, SvfMode::Translate);
        }
    }
}
