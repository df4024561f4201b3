//! Convexification of `Q~ = Q - T k H phi` (eq. 14) on the matrices the Hessian-on step meets:
//! the recorded closed-loop trial (the step bench's `trajectory`), replayed through one
//! Hessian-on controller. Prints a census first: how many of the trial's active-term `Q~` need
//! clipping, and how many eigenvalues each of those has below the floor.
#![allow(missing_docs)]
use criterion::{criterion_group, Criterion};
use ivf_bench::report::{finish, record, BenchMeta};
use ivf_control::ControlSettings;
use ivf_control::{Backend, Controller, Scheme, SvfMode};
use ivf_ik::eigen::SymmetricEigen7;
use ivf_ik::formulation::convexify;
use ivf_ik::{BetaTermState, Hessian};
use ivf_kinematics::{KinematicsData, Q7};
use nalgebra::SMatrix;
use std::hint::black_box;

/// The raw `Q~` of every step of the recorded trial where the beta term acts, and how many of
/// them the controller's own diagnostics report clipped (a check that they are the step's).
fn trial_matrices(settings: &ControlSettings) -> (Vec<SMatrix<f64, 7, 7>>, usize) {
    let robot = ivf_kinematics::kuka_lbr_med7_r800();
    let recorded =
        ivf_harness::latency::Workload::closed_loop(&robot).expect("built-in experiment");
    let run = &recorded.runs[0];
    let c = Controller::for_fixture(
        &robot,
        Default::default(),
        &run.start,
        run.target,
        Scheme::Ivf,
        Backend::QP_GOLDFARB_IDNANI,
        settings.clone(),
    )
    .expect("valid fixture");
    let mut ws = c.workspace();
    let mut scratch = KinematicsData::new(&robot);
    let q_weight = SMatrix::from_diagonal(&Q7::from(settings.ik.q_weight));
    let (mut out, mut clipped) = (Vec::new(), 0);
    for (q, f, tau) in &run.states {
        let Ok(step) = c.step(&mut ws, q, f, tau, SvfMode::Translate) else {
            continue;
        };
        let term = c.beta_term_of(&mut ws, q, f, tau, &step, &mut scratch);
        if term.state == BetaTermState::Active && step.diagnostics.beta_term == term.state {
            out.push(q_weight - term.hess * settings.control_loop.period);
            clipped += step.diagnostics.convexification.clipped as usize;
        }
    }
    (out, clipped)
}

/// Print the census; returns the matrices that need clipping.
fn census(
    matrices: &[SMatrix<f64, 7, 7>],
    floor: f64,
    by_controller: usize,
) -> Vec<SMatrix<f64, 7, 7>> {
    let (mut clipped, mut below) = (Vec::new(), [0usize; 8]);
    for p in matrices {
        if convexify(&mut p.clone_owned(), floor).clipped {
            clipped.push(*p);
            let eig = SymmetricEigen7::new(p).expect("finite");
            below[eig.eigenvalues.iter().filter(|&&l| l < floor).count()] += 1;
        }
    }
    assert_eq!(
        clipped.len(),
        by_controller,
        "the rebuilt Q~ are not the controller's: it clipped {by_controller}"
    );
    eprintln!(
        "convexify: {} active-term Q~ along the trial, {} clipped; eigenvalues below the floor \
         per clipped Q~ (count: matrices): {:?}",
        matrices.len(),
        clipped.len(),
        below
            .iter()
            .enumerate()
            .filter(|(_, &n)| n > 0)
            .collect::<Vec<_>>()
    );
    clipped
}

fn bench(c: &mut Criterion) {
    let mut ik = ControlSettings::default();
    ik.ik.hessian = Hessian::Analytic;
    let floor = ik.ik.eigenvalue_floor();
    let (all, by_controller) = trial_matrices(&ik);
    let clipped = census(&all, floor, by_controller);
    let mut g = c.benchmark_group("convexify");
    let meta = |w: &str| BenchMeta {
        backend: "qp-goldfarb-idnani".into(),
        hessian: "analytic".into(),
        workload: w.into(),
        ..Default::default()
    };
    for (name, set) in [("trajectory", &all), ("trajectory clipped", &clipped)] {
        if set.is_empty() {
            continue;
        }
        let mut k = 0;
        let id = format!("convexify / {name}");
        g.bench_function(&id, |b| {
            record(&id, meta(&format!("recorded trial, {name} Q~")));
            b.iter(|| {
                k = (k + 1) % set.len();
                let mut p = set[k];
                black_box(convexify(black_box(&mut p), floor));
                p
            })
        });
    }
    if !clipped.is_empty() {
        let mut k = 0;
        let id = "eigen7 / trajectory clipped";
        g.bench_function(id, |b| {
            record(id, meta("recorded trial, clipped Q~"));
            b.iter(|| {
                k = (k + 1) % clipped.len();
                black_box(SymmetricEigen7::new(black_box(&clipped[k])))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    ivf_bench::report::start();
    benches();
    Criterion::default().configure_from_args().final_summary();
    finish("convexify", None);
}
