//! QP solvers on I-VF problems from the pipeline. Targets for our dense solver: <= 1 us median
//! for the paper's QP (no joint limits), <= 2 us with joint limits.
#![allow(missing_docs)]
use criterion::{criterion_group, Criterion};
use ivf_bench::{
    pipeline_problems,
    report::{finish, record, BenchMeta},
    trajectory_problems,
};
use ivf_qp::clarabel_qp::UpdateMode;
use ivf_qp::{ClarabelSettings, ClarabelSolver, GoldfarbIdnani, GoldfarbIdnaniSettings, QpSolver};
use std::hint::black_box;

fn bench_solver(
    c: &mut Criterion,
    name: &str,
    probs: &[ivf_qp::QpProblem<7, 6>],
    solver: &mut dyn QpSolver<7, 6>,
) {
    let mut k = 0;
    // "solver settings / limits / set": the workload is what follows the solver.
    let workload = name.split(" / ").skip(1).collect::<Vec<_>>().join(" / ");
    let meta = BenchMeta {
        backend: solver.name().to_string(),
        workload,
        ..Default::default()
    };
    c.benchmark_group("qp").bench_function(name, |b| {
        record(name, meta.clone());
        b.iter(|| {
            k = (k + 1) % probs.len();
            black_box(solver.solve(black_box(&probs[k])))
        })
    });
}

fn qp(c: &mut Criterion) {
    for (lim, jl) in [("paper", false), ("joint-limits", true)] {
        for (set, probs) in [
            ("random", pipeline_problems(64, jl)),
            ("trajectory", trajectory_problems(1000, jl)),
        ] {
            let id = |s: &str| format!("{s} / {lim} / {set}");
            // Validation settings (KKT residuals, closed-form refinement), and the control
            // loop's (no residuals, no refinement: it reads only x); warm and cold each.
            for (suffix, dense) in [
                ("", GoldfarbIdnaniSettings::default()),
                (", control loop", GoldfarbIdnaniSettings::control_loop()),
            ] {
                let dense = dense.measure_time(false);
                for (start, warm) in [("warm", true), ("cold", false)] {
                    bench_solver(
                        c,
                        &id(&format!("goldfarb-idnani {start}{suffix}")),
                        &probs,
                        &mut GoldfarbIdnani::new(dense.warm_start(warm)),
                    );
                }
            }
            bench_solver(
                c,
                &id("clarabel update"),
                &probs,
                &mut ClarabelSolver::new(ClarabelSettings::default()),
            );
            bench_solver(
                c,
                &id("clarabel rebuild"),
                &probs,
                &mut ClarabelSolver::new(ClarabelSettings {
                    mode: UpdateMode::Rebuild,
                    ..Default::default()
                }),
            );
            #[cfg(feature = "faer")]
            bench_solver(
                c,
                &id("clarabel-faer update"),
                &probs,
                &mut ClarabelSolver::new(ClarabelSettings {
                    linear_solver: ivf_qp::LinearSolver::Faer,
                    ..Default::default()
                }),
            );
            #[cfg(feature = "osqp")]
            {
                use ivf_qp::{OsqpSettings, OsqpSolver};
                bench_solver(
                    c,
                    &id("osqp 1e-9"),
                    &probs,
                    &mut OsqpSolver::new(OsqpSettings::validation()),
                );
                bench_solver(
                    c,
                    &id("osqp 1e-6"),
                    &probs,
                    &mut OsqpSolver::new(OsqpSettings::default()),
                );
            }
        }
    }
}

criterion_group!(benches, qp);

fn main() {
    ivf_bench::report::start();
    benches();
    Criterion::default().configure_from_args().final_summary();
    finish("qp", Some("goldfarb-idnani warm / paper / trajectory"));
}
