//! Simulated seconds per wall-clock second: one closed-loop trial of exp2's first subject per
//! scheme and back-end (S-VF on exp1's set-up, where the paper runs it).
#![allow(missing_docs)]
use criterion::{criterion_group, Criterion};
use ivf_bench::report::{finish, median_ns, record, BenchMeta};
use ivf_control::{Backend, Scheme};
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_sim::trial::run_trial;
use ivf_sim::Experiment;
use rand::SeedableRng;
use std::hint::black_box;
use std::sync::Mutex;

static SIMULATED: Mutex<Vec<(String, f64)>> = Mutex::new(Vec::new());

fn sim(c: &mut Criterion) {
    let robot = kuka_lbr_med7_r800();
    let mut g = c.benchmark_group("sim");
    g.sample_size(10);
    for (exp, scheme) in [
        ("exp2", Scheme::Ivf),
        ("exp2", Scheme::Vf),
        ("exp2", Scheme::Adm),
        ("exp1", Scheme::Svf),
    ] {
        let e = Experiment::load(exp, &robot).expect("built-in experiment");
        let subject = ivf_sim::runner::subjects(&e)[0];
        let backends = [
            Backend::CLASSICAL,
            Backend::QP_GOLDFARB_IDNANI,
            Backend::QP_CLARABEL,
            Backend::QP_OSQP,
        ];
        for backend in backends.into_iter().filter(|b| b.available()) {
            let setup = e.trial_setup(&robot, scheme, backend, ivf_sim::Record::Metrics);
            let name = format!("{scheme} / {backend}");
            let trial = || {
                run_trial(
                    &robot,
                    &setup,
                    subject,
                    (0, 0),
                    &mut rand_chacha::ChaCha8Rng::seed_from_u64(7),
                )
                .expect("valid set-up")
            };
            let simulated = trial().metrics.time_s;
            g.bench_function(&name, |b| {
                record(
                    &name,
                    BenchMeta {
                        backend: backend.name().into(),
                        workload: format!("{exp} trial, first subject, {scheme}"),
                        ..Default::default()
                    },
                );
                SIMULATED
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((name.clone(), simulated));
                b.iter(|| black_box(trial()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, sim);

fn main() {
    ivf_bench::report::start();
    benches();
    Criterion::default().configure_from_args().final_summary();
    let mut seen = Vec::new();
    println!("\nsim: simulated seconds per wall-clock second (median trial time of this run)");
    println!(
        "{:<32} {:>12} {:>14} {:>12}",
        "scheme / back-end", "simulated s", "median wall s", "sim s/wall s"
    );
    for (name, simulated) in SIMULATED.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        if seen.contains(name) {
            continue;
        }
        seen.push(name.clone());
        if let Some(ns) = median_ns("sim", name) {
            println!(
                "{:<32} {:>12.2} {:>14.4} {:>12.1}",
                name,
                simulated,
                ns * 1e-9,
                simulated / (ns * 1e-9)
            );
        }
    }
    finish("sim", None);
}
