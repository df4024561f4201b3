//! The full control step, `Controller::step` (FK, Jacobian, guidance, scheme, beta with its
//! gradient, formulation, solve), for every back-end and option. Target: qp-goldfarb-idnani,
//! analytic, Hessian off <= 2 us median (a numpy + Pinocchio + qpsolvers step takes about
//! 400 us here).
#![allow(missing_docs)]
use clap::ValueEnum;
use criterion::{criterion_group, Criterion};
use ivf_bench::{
    active_states, controller,
    report::{print_recorded, record},
};
use ivf_control::{BackendKind, Scheme};
use ivf_guidance::GradientMethod;
use ivf_ik::{Hessian, IkSettings};
use std::hint::black_box;

/// Every available back-end; the QP ones with every gradient and Hessian option.
fn variants() -> Vec<(String, BackendKind, IkSettings)> {
    let mut v = Vec::new();
    for &kind in BackendKind::value_variants()
        .iter()
        .filter(|k| k.available() && **k != BackendKind::QpClarabelFaer)
    {
        for &g in GradientMethod::value_variants() {
            let hessians: &[Hessian] = if kind.is_qp() {
                Hessian::value_variants()
            } else {
                &[Hessian::Off] // the projector has no cost to put it in
            };
            for &h in hessians {
                let name = if kind.is_qp() {
                    format!("{kind} / {g} / hessian {h}")
                } else {
                    format!("{kind} / {g}")
                };
                let ik = IkSettings {
                    gradient: g,
                    hessian: h,
                    ..Default::default()
                };
                v.push((name, kind, ik));
            }
        }
    }
    v
}

fn step(c: &mut Criterion) {
    let states = active_states(32);
    let mut g = c.benchmark_group("step");
    for (name, kind, ik) in variants() {
        // One controller and workspace per state (each has its own fixture), set up once.
        let mut loops: Vec<_> = states
            .iter()
            .map(|s| {
                let c = controller(s, Scheme::Ivf, kind, ik.clone());
                let ws = c.workspace();
                (c, ws)
            })
            .collect();
        let mut k = 0;
        g.bench_function(&name, |b| {
            record(&name);
            b.iter(|| {
                k = (k + 1) % states.len();
                let s = &states[k];
                let (c, ws) = &mut loops[k];
                black_box(c.step(ws, black_box(&s.q), &s.force, &s.torque))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    print_recorded("step", Some("qp-goldfarb-idnani / analytic / hessian off"));
}
