//! The full control step (FK, Jacobian, guidance, beta with its gradient, formulation, solve)
//! for every back-end and option. Target: qp-dense, analytic, Hessian off <= 2 us median
//! (a numpy + Pinocchio + qpsolvers step takes about 400 us here).
#![allow(missing_docs)]
use criterion::{criterion_group, Criterion};
use ivf_bench::{
    report::{print_recorded, record},
    sample_states,
};
use ivf_guidance::{GradientMethod, Guidance, GuidanceParams, GuidanceState};
use ivf_ik::{Backend, BackendKind, IkBackend, IkSettings, StepInput};
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData};
use std::hint::black_box;

fn variants() -> Vec<(String, BackendKind, IkSettings)> {
    let mut v = vec![(
        "classical / analytic".to_string(),
        BackendKind::Classical,
        IkSettings::default(),
    )];
    for kind in [
        BackendKind::QpDense,
        BackendKind::QpClarabel,
        BackendKind::QpOsqp,
    ] {
        for g in [GradientMethod::Analytic, GradientMethod::Numeric] {
            for h in [false, true] {
                let name = format!(
                    "{} / {} / hessian {}",
                    kind.name(),
                    g.name(),
                    if h { "on" } else { "off" }
                );
                v.push((
                    name,
                    kind,
                    IkSettings {
                        gradient: g,
                        hessian: h,
                        ..Default::default()
                    },
                ));
            }
        }
    }
    v.push((
        "classical / numeric".to_string(),
        BackendKind::Classical,
        IkSettings {
            gradient: GradientMethod::Numeric,
            ..Default::default()
        },
    ));
    v
}

fn step(c: &mut Criterion) {
    let robot = kuka_lbr_med7_r800();
    let states = sample_states(32);
    let guides: Vec<Guidance> = states
        .iter()
        .map(|s| Guidance::new(GuidanceParams::default(), &s.start, s.target).unwrap())
        .collect();
    let mut g = c.benchmark_group("step");
    for (name, kind, settings) in variants() {
        let mut backend = Backend::new(kind, &robot, settings).unwrap();
        let mut kin = KinematicsData::new(&robot);
        let mut gs = GuidanceState::default();
        let mut k = 0;
        g.bench_function(&name, |b| {
            record(&name);
            b.iter(|| {
                k = (k + 1) % states.len();
                let s = &states[k];
                robot.fk_jacobian(black_box(&s.q), &mut kin);
                let out = guides[k].evaluate(&mut gs, &kin.tcp, &s.force, &s.torque);
                black_box(backend.step(&StepInput {
                    q: &s.q,
                    kin: &kin,
                    guidance: &out,
                    target: &s.target,
                    force: &s.force,
                    torque: &s.torque,
                    beta_enabled: true,
                }))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    print_recorded("step", Some("qp-dense / analytic / hessian off"));
}
