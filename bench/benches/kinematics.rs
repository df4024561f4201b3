//! FK alone and FK + Jacobian for the KUKA preset (target: FK + Jacobian <= 150 ns median), and
//! the same arm from its URDF through the joint-placement model (target: at most 2x the DH path).
#![allow(missing_docs)] // criterion_group! generates undocumented functions
use criterion::{criterion_group, Criterion};
use ivf_bench::sample_configurations;
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Robot7, UrdfChain};
use std::hint::black_box;

fn kinematics(c: &mut Criterion) {
    let dh = kuka_lbr_med7_r800();
    let urdf = Robot7::from_urdf_str(
        include_str!("../../robots/kuka_lbr_med7_r800.urdf"),
        &UrdfChain::default(),
    )
    .expect("the committed URDF loads");
    let mut data = KinematicsData::new(&dh);
    let qs = sample_configurations(64);
    let mut g = c.benchmark_group("kinematics");
    let mut k = 0;
    for (label, robot) in [("", &dh), (" urdf", &urdf)] {
        g.bench_function(format!("fk{label}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                robot.forward_kinematics(black_box(&qs[k]), &mut data);
                black_box(&data.tcp);
            })
        });
        g.bench_function(format!("fk+jacobian{label}"), |b| {
            b.iter(|| {
                k = (k + 1) % qs.len();
                robot.fk_jacobian(black_box(&qs[k]), &mut data);
                black_box(&data.jacobian);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, kinematics);

fn trig(c: &mut Criterion) {
    let qs = sample_configurations(64);
    let mut k = 0;
    // The seven sin/cos pairs by libm, one call each: what the FK spent before it took all seven
    // from wide's four-lane kernel (the kernel took FK + Jacobian from 102 to 84 ns).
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
