//! FK alone and FK + Jacobian for the KUKA preset (target: FK + Jacobian <= 150 ns median).
#![allow(missing_docs)] // criterion_group! generates undocumented functions
use criterion::{criterion_group, Criterion};
use ivf_bench::sample_configurations;
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData};
use std::hint::black_box;

fn kinematics(c: &mut Criterion) {
    let kuka = kuka_lbr_med7_r800();
    let mut data = KinematicsData::new(&kuka);
    let qs = sample_configurations(64);
    let mut g = c.benchmark_group("kinematics");
    let mut k = 0;
    g.bench_function("fk", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            kuka.forward_kinematics(black_box(&qs[k]), &mut data);
            black_box(&data.tcp);
        })
    });
    g.bench_function("fk+jacobian", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            kuka.fk_jacobian(black_box(&qs[k]), &mut data);
            black_box(&data.jacobian);
        })
    });
    g.finish();
}

criterion_group!(benches, kinematics);

fn trig(c: &mut Criterion) {
    let qs = sample_configurations(64);
    let mut k = 0;
    // The floor under FK: the seven sin/cos pairs it cannot avoid.
    c.benchmark_group("kinematics")
        .bench_function("sin_cos x7", |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                let q = black_box(&qs[k]);
                let mut acc = 0.0;
                for i in 0..7 {
                    let (s, c) = q[i].sin_cos();
                    acc += s * c;
                }
                black_box(acc)
            })
        });
}
criterion_group!(trig_group, trig);
fn main() {
    ivf_bench::report::start();
    benches();
    trig_group();
    Criterion::default().configure_from_args().final_summary();
    ivf_bench::report::finish("kinematics", None);
}
