//! The full control step, `Controller::step` (FK, Jacobian, guidance, scheme, beta with its
//! gradient, formulation, solve), for every back-end and option, on two workloads:
//! `trajectory`, the consecutive states of a recorded closed-loop trial through one controller
//! (what the loop sees: warm starts between neighbours), and `random`, 32 unrelated active states
//! each with its own controller. Target: qp-goldfarb-idnani, analytic, Hessian off <= 2 us
//! median (a numpy + Pinocchio + qpsolvers step takes about 400 us here).
#![allow(missing_docs)]
use criterion::{criterion_group, Criterion};
use ivf_bench::{
    active_states, controller,
    report::{finish, record, BenchMeta},
};
use ivf_control::{Backend, ControlSettings, Scheme, SvfMode};
use ivf_guidance::GradientMethod;
use ivf_ik::Hessian;
use std::hint::black_box;
use strum::VariantArray;

/// Every available back-end; the QP ones with every gradient and Hessian option.
fn variants() -> Vec<(String, Backend, ControlSettings)> {
    let mut v = Vec::new();
    for kind in Backend::ALL
        .into_iter()
        .filter(|k| k.available() && *k != Backend::QP_CLARABEL_FAER)
    {
        for &g in GradientMethod::VARIANTS {
            let hessians: &[Hessian] = if kind.is_qp() {
                Hessian::VARIANTS
            } else {
                &[Hessian::Off] // the projector has no cost to put it in
            };
            for &h in hessians {
                // The ids the benchmark history has used.
                let name = match (kind.is_qp(), h) {
                    (false, _) => format!("{kind} / {g}"),
                    (true, Hessian::Off) => format!("{kind} / {g} / hessian off"),
                    (true, Hessian::Analytic) => format!("{kind} / {g} / hessian on"),
                    (true, Hessian::Numeric) => format!("{kind} / {g} / hessian on numeric"),
                };
                let mut settings = ControlSettings::default();
                settings.beta.gradient = g;
                settings.ik.hessian = h;
                v.push((name, kind, settings));
            }
        }
    }
    v
}

fn step(c: &mut Criterion) {
    let robot = ivf_kinematics::kuka_lbr_med7_r800();
    let recorded =
        ivf_harness::latency::Workload::closed_loop(&robot).expect("built-in experiment");
    let run = &recorded.runs[0];
    let states = active_states(32);
    let mut g = c.benchmark_group("step");
    for (name, kind, ik) in variants() {
        let meta = |workload: &str| BenchMeta {
            backend: kind.name().into(),
            gradient: ik.beta.gradient.name().into(),
            hessian: if kind.is_qp() {
                ik.ik.hessian.name().into()
            } else {
                String::new()
            },
            workload: workload.into(),
        };
        // One controller along the recorded trial; a replay starts from a reset workspace.
        let traj = ivf_control::Controller::for_fixture(
            &robot,
            Default::default(),
            &run.start,
            run.target,
            Scheme::Ivf,
            kind,
            ik.clone(),
        )
        .expect("valid fixture");
        let mut ws = traj.workspace();
        let mut k = 0;
        let id = format!("trajectory / {name}");
        g.bench_function(&id, |b| {
            record(&id, meta("closed-loop trajectory"));
            b.iter(|| {
                let (q, f, tau) = &run.states[k];
                k += 1;
                if k == run.states.len() {
                    k = 0;
                    ws.reset();
                }
                black_box(traj.step(&mut ws, black_box(q), f, tau, SvfMode::Translate))
            })
        });
        // One controller and workspace per unrelated state (each has its own fixture).
        let mut loops: Vec<_> = states
            .iter()
            .map(|s| {
                let c = controller(s, Scheme::Ivf, kind, ik.clone());
                let ws = c.workspace();
                (c, ws)
            })
            .collect();
        let mut k = 0;
        let id = format!("random / {name}");
        g.bench_function(&id, |b| {
            record(&id, meta("32 random active states"));
            b.iter(|| {
                k = (k + 1) % states.len();
                let s = &states[k];
                let (c, ws) = &mut loops[k];
                black_box(c.step(ws, black_box(&s.q), &s.force, &s.torque, SvfMode::Translate))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step);

fn main() {
    ivf_bench::report::start();
    benches();
    Criterion::default().configure_from_args().final_summary();
    finish(
        "step",
        Some("trajectory / qp-goldfarb-idnani / analytic / hessian off"),
    );
}
