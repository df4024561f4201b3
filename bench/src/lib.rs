//! Shared inputs for the benchmarks: deterministic, representative joint configurations.

use ivf_kinematics::Q7;

/// A set of configurations spread over the KUKA workspace, away from singularities, so that a
/// benchmark does not measure one lucky point.
pub fn sample_configurations(n: usize) -> Vec<Q7> {
    // A fixed low-discrepancy sequence (golden-ratio steps) within +-1 rad per joint.
    let g = 0.618_033_988_749_895_f64;
    (0..n)
        .map(|k| {
            Q7::from_fn(|i, _| {
                let u = ((k as f64 + 1.0) * g * (i as f64 + 1.0)).fract();
                (2.0 * u - 1.0) * if i == 3 { 0.8 } else { 1.0 } + if i == 3 { -1.0 } else { 0.0 }
            })
        })
        .collect()
}

use ivf_guidance::{beta, Target};
use ivf_kinematics::{kuka_lbr_med7_r800, so3, KinematicsData};
use nalgebra::Vector3;

/// A state of the I-VF pipeline for benchmarks: configuration, fixture start, target, wrench.
#[derive(Clone, Copy, Debug)]
pub struct BenchState {
    /// Joint positions.
    pub q: Q7,
    /// Fixture start position.
    pub start: Vector3<f64>,
    /// Target pose.
    pub target: Target,
    /// Operator force (N).
    pub force: Vector3<f64>,
    /// Operator torque (N m).
    pub torque: Vector3<f64>,
}

/// `n` deterministic states where beta and its gradient are defined: targets 10-40 cm away,
/// 20-100 deg off in orientation, forces of 5-15 N roughly toward the target.
pub fn sample_states(n: usize) -> Vec<BenchState> {
    let kuka = kuka_lbr_med7_r800();
    let mut kin = KinematicsData::new(&kuka);
    let g = 0.754_877_666_246_692_7_f64;
    let mut out = Vec::with_capacity(n);
    for (k, q) in sample_configurations(4 * n + 16).into_iter().enumerate() {
        if out.len() == n {
            break;
        }
        let k = k + 1;
        let u = |j: usize| ((k as f64) * g * (j as f64 + 1.3)).fract();
        kuka.forward_kinematics(&q, &mut kin);
        let dir = Vector3::new(u(0) - 0.5, u(1) - 0.5, u(2) - 0.5);
        let axis = Vector3::new(u(3) - 0.5, u(4) - 0.5, u(5) - 0.5);
        if dir.norm() < 0.1 || axis.norm() < 0.1 {
            continue;
        }
        let p = kin.tcp.translation;
        let target = Target {
            position: p + dir.normalize() * (0.1 + 0.3 * u(6)),
            rotation: so3::exp(&(axis.normalize() * (0.35 + 1.4 * u(7)))) * kin.tcp.rotation,
        };
        let Ok(b) = beta::beta(&kin.tcp, &target) else {
            continue;
        };
        if b.beta.sin() < 0.1 {
            continue;
        }
        let to = target.position - p;
        out.push(BenchState {
            q,
            start: p - to * (0.2 * u(8)),
            target,
            force: to.normalize() * (5.0 + 10.0 * u(9))
                + Vector3::new(u(10) - 0.5, u(11) - 0.5, 0.0) * 4.0,
            torque: axis.normalize() * 0.5 + Vector3::new(0.0, 0.0, u(12) - 0.5) * 0.4,
        });
    }
    out
}

pub mod report;

use ivf_guidance::{Guidance, GuidanceParams, GuidanceState};
use ivf_ik::scenario::{random_state, StateKind};
use ivf_ik::{Backend, BackendKind, IkBackend, IkSettings, StepInput};
use ivf_qp::QpProblem;
use rand::SeedableRng;

/// `n` I-VF QPs from the pipeline (general states, contact, beta defined), with or without joint
/// limits: the problems the control loop solves.
pub fn pipeline_problems(n: usize, joint_limits: bool) -> Vec<QpProblem<7, 6>> {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let settings = IkSettings {
        joint_limits,
        ..Default::default()
    };
    let mut backend = Backend::new(BackendKind::QpDense, &robot, settings).expect("valid settings");
    let mut kin = KinematicsData::new(&robot);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let s = random_state(&mut rng, &robot, &params, StateKind::General);
        let o = s
            .step(&robot, &params, &mut backend, &mut kin)
            .expect("valid fixture");
        if o.diagnostics.status.is_solved()
            && o.diagnostics.beta_term == ivf_ik::BetaTermState::Active
        {
            out.push(backend.last_problem().expect("a QP back-end").clone());
        }
    }
    out
}

/// `n` consecutive QPs of a closed-loop run (`q += qdot T` with the dense back-end) under a
/// constant push toward the target: the sequence a warm start is meant for.
pub fn trajectory_problems(n: usize, joint_limits: bool) -> Vec<QpProblem<7, 6>> {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let settings = IkSettings {
        joint_limits,
        ..Default::default()
    };
    let period = settings.period;
    let mut backend = Backend::new(BackendKind::QpDense, &robot, settings).expect("valid settings");
    let s = sample_states(1)[0];
    let g = Guidance::new(params, &s.start, s.target).expect("valid fixture");
    let mut kin = KinematicsData::new(&robot);
    let mut gs = GuidanceState::default();
    let mut q = s.q;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        robot.fk_jacobian(&q, &mut kin);
        let go = g.evaluate(&mut gs, &kin.tcp, &s.force, &s.torque);
        let o = backend.step(&StepInput {
            q: &q,
            kin: &kin,
            guidance: &go,
            target: &s.target,
            force: &s.force,
            torque: &s.torque,
            beta_enabled: true,
        });
        out.push(backend.last_problem().expect("a QP back-end").clone());
        q += o.qdot * period;
    }
    out
}
