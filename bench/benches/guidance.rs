//! Guidance evaluation; beta with its analytic and numeric gradient; the Hessian.
//! Targets: beta + analytic gradient <= 100 ns beyond FK + Jacobian, >= 10x cheaper than numeric.
#![allow(missing_docs)] // criterion_group! generates undocumented functions
use criterion::{criterion_group, Criterion};
use ivf_bench::active_states;
use ivf_guidance::{beta, Guidance, GuidanceParams, GuidanceState};
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData};
use std::hint::black_box;

fn guidance(c: &mut Criterion) {
    let kuka = kuka_lbr_med7_r800();
    let states = active_states(32);
    let mut kins: Vec<KinematicsData<7>> = states
        .iter()
        .map(|s| {
            let mut d = KinematicsData::new(&kuka);
            kuka.fk_jacobian(&s.q, &mut d);
            d
        })
        .collect();
    let guides: Vec<Guidance> = states
        .iter()
        .map(|s| Guidance::new(GuidanceParams::default(), &s.start, s.target).unwrap())
        .collect();
    let mut kin = KinematicsData::new(&kuka);
    let mut scratch = KinematicsData::new(&kuka);
    let mut g = c.benchmark_group("guidance");
    let mut k = 0;
    let n = states.len();
    g.bench_function("evaluate (eq. 1-5)", |b| {
        let mut st = GuidanceState::default();
        b.iter(|| {
            k = (k + 1) % n;
            let s = &states[k];
            black_box(guides[k].evaluate(&mut st, black_box(&kins[k].tcp), &s.force, &s.torque))
        })
    });
    g.bench_function("fk+jacobian", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            kuka.fk_jacobian(black_box(&states[k].q), &mut kin);
            black_box(&kin.jacobian);
        })
    });
    g.bench_function("fk+jacobian+beta+analytic gradient", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            kuka.fk_jacobian(black_box(&states[k].q), &mut kin);
            black_box(beta::gradient_analytic(&kin.tcp, &kin.jacobian, &states[k].target).ok())
        })
    });
    g.bench_function("beta+analytic gradient (FK given)", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            let d = &mut kins[k];
            black_box(
                beta::gradient_analytic(black_box(&d.tcp), &d.jacobian, &states[k].target).ok(),
            )
        })
    });
    g.bench_function("beta+numeric gradient", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            black_box(
                beta::gradient_numeric(
                    &kuka,
                    black_box(&states[k].q),
                    &states[k].target,
                    &mut scratch,
                )
                .ok(),
            )
        })
    });
    g.bench_function("hessian analytic", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            let d = &kins[k];
            black_box(
                beta::hessian_analytic(black_box(&d.tcp), &d.jacobian, &states[k].target).ok(),
            )
        })
    });
    g.bench_function("hessian (numeric of analytic gradient)", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            black_box(
                beta::hessian_numeric(
                    &kuka,
                    black_box(&states[k].q),
                    &states[k].target,
                    &mut scratch,
                )
                .ok(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, guidance);
fn main() {
    ivf_bench::report::start();
    benches();
    Criterion::default().configure_from_args().final_summary();
    ivf_bench::report::finish("guidance", None);
}
