//! Properties of one control step: no contact no motion, no allocation, finite bounded output.

use ivf_guidance::{Guidance, GuidanceParams, GuidanceState};
use ivf_ik::scenario::{random_state, StateKind};
use ivf_ik::{Backend, BackendKind, BetaTermState, IkBackend, IkSettings, StepInput};
use ivf_kinematics::alloc_counter::{count_allocations, CountingAllocator};
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Q7};
use nalgebra::Vector3;
use rand::SeedableRng;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

const ALL: [BackendKind; 4] = [
    BackendKind::Classical,
    BackendKind::QpDense,
    BackendKind::QpClarabel,
    BackendKind::QpOsqp,
];

#[test]
fn no_contact_no_motion() {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut kin = KinematicsData::new(&robot);
    for k in 0..100 {
        let s = random_state(&mut rng, &robot, &params, StateKind::ALL[k % 4]);
        let g = Guidance::new(params.clone(), &s.start, s.target).unwrap();
        robot.fk_jacobian(&s.q, &mut kin);
        let zero = Vector3::zeros();
        let out = g.evaluate(&mut GuidanceState::default(), &kin.tcp, &zero, &zero);
        for kind in ALL {
            let mut b = Backend::new(kind, &robot, IkSettings::default()).unwrap();
            let o = b.step(&StepInput {
                q: &s.q,
                kin: &kin,
                guidance: &out,
                target: &s.target,
                force: &zero,
                torque: &zero,
                beta_enabled: true,
            });
            assert_eq!(o.diagnostics.beta_term, BetaTermState::NoContact);
            assert!(o.qdot.amax() < 1e-12, "{}: {:?}", kind.name(), o.qdot);
        }
    }
}

#[test]
fn output_is_finite_and_within_velocity_limits() {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
    let mut kin = KinematicsData::new(&robot);
    for k in 0..400 {
        let mut s = random_state(&mut rng, &robot, &params, StateKind::ALL[k % 4]);
        if k % 10 == 0 {
            s.q = Q7::zeros(); // exactly singular
        }
        s.force *= 20.0; // 400 N pushes
        let g = Guidance::new(params.clone(), &s.start, s.target).unwrap();
        robot.fk_jacobian(&s.q, &mut kin);
        let out = g.evaluate(&mut GuidanceState::default(), &kin.tcp, &s.force, &s.torque);
        for kind in ALL {
            let settings = IkSettings {
                hessian: k % 2 == 0,
                k: 5.0,
                ..Default::default()
            };
            let mut b = Backend::new(kind, &robot, settings).unwrap();
            let o = b.step(&StepInput {
                q: &s.q,
                kin: &kin,
                guidance: &out,
                target: &s.target,
                force: &s.force,
                torque: &s.torque,
                beta_enabled: true,
            });
            for i in 0..7 {
                assert!(
                    o.qdot[i].is_finite()
                        && o.qdot[i].abs() <= robot.velocity_limits()[i] * (1.0 + 1e-12),
                    "{} {k}: {:?}",
                    kind.name(),
                    o.qdot
                );
            }
        }
    }
}

#[test]
fn dense_qp_step_does_not_allocate() {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let states: Vec<_> = (0..50)
        .map(|k| random_state(&mut rng, &robot, &params, StateKind::ALL[k % 4]))
        .collect();
    let guides: Vec<_> = states
        .iter()
        .map(|s| Guidance::new(params.clone(), &s.start, s.target).unwrap())
        .collect();
    for settings in [
        IkSettings::default(),
        IkSettings {
            hessian: true,
            joint_limits: true,
            gradient: ivf_guidance::GradientMethod::Numeric,
            ..Default::default()
        },
    ] {
        for kind in [BackendKind::QpDense, BackendKind::Classical] {
            let mut b = Backend::new(kind, &robot, settings.clone()).unwrap();
            let mut kin = KinematicsData::new(&robot);
            let mut gs = GuidanceState::default();
            let ((), n) = count_allocations(|| {
                for (s, g) in states.iter().zip(&guides) {
                    robot.fk_jacobian(&s.q, &mut kin);
                    let out = g.evaluate(&mut gs, &kin.tcp, &s.force, &s.torque);
                    let o = b.step(&StepInput {
                        q: &s.q,
                        kin: &kin,
                        guidance: &out,
                        target: &s.target,
                        force: &s.force,
                        torque: &s.torque,
                        beta_enabled: true,
                    });
                    std::hint::black_box(o);
                }
            });
            assert_eq!(n, 0, "{} allocated {n} times", kind.name());
        }
    }
}
