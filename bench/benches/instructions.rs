//! Instruction counts (Callgrind, through gungraun) of the pieces of the control step, for the
//! deterministic regression gate `scripts/check-perf.sh`: wall-clock medians on this shared
//! 2-core machine move by tens of percent between runs, instruction counts do not. Each
//! benchmark runs a fixed batch of inputs; set-up (drawing states, building controllers) is
//! outside the measurement, and so is the tear-down: each benchmark returns its input, so that
//! freeing it (heap work that says nothing of the step) happens after the measured function.
#![allow(missing_docs)]
use gungraun::{library_benchmark, library_benchmark_group, main};
use ivf_bench::{active_states, controller, pipeline_problems};
use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode, Workspace};
use ivf_guidance::{beta, Guidance, GuidanceParams, GuidanceState};
use ivf_harness::states::IvfState;
use ivf_ik::Hessian;
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Robot7};
use ivf_qp::{GoldfarbIdnani, GoldfarbIdnaniSettings, QpProblem, QpSolver};
use std::hint::black_box;

/// Inputs per benchmark.
const BATCH: usize = 16;

struct Kin {
    robot: Robot7,
    data: KinematicsData<7>,
    states: Vec<IvfState>,
}

fn kin() -> Kin {
    let robot = kuka_lbr_med7_r800();
    Kin {
        data: KinematicsData::new(&robot),
        robot,
        states: active_states(BATCH),
    }
}

#[library_benchmark]
#[bench::batch(kin())]
fn fk_jacobian(mut k: Kin) -> (f64, Kin) {
    let mut acc = 0.0;
    for s in &k.states {
        k.robot.fk_jacobian(black_box(&s.q), &mut k.data);
        acc += k.data.jacobian[(0, 0)];
    }
    (black_box(acc), k)
}

struct Guided {
    kins: Vec<KinematicsData<7>>,
    guides: Vec<Guidance>,
    states: Vec<IvfState>,
}

fn guided() -> Guided {
    let robot = kuka_lbr_med7_r800();
    let states = active_states(BATCH);
    let kins = states
        .iter()
        .map(|s| {
            let mut d = KinematicsData::new(&robot);
            robot.fk_jacobian(&s.q, &mut d);
            d
        })
        .collect();
    let guides = states
        .iter()
        .map(|s| Guidance::new(GuidanceParams::default(), &s.start, s.target).unwrap())
        .collect();
    Guided {
        kins,
        guides,
        states,
    }
}

#[library_benchmark]
#[bench::batch(guided())]
fn guidance_evaluate(g: Guided) -> (f64, Guided) {
    let mut acc = 0.0;
    for ((s, k), gd) in g.states.iter().zip(&g.kins).zip(&g.guides) {
        let out = gd.evaluate(
            &mut GuidanceState::default(),
            black_box(&k.tcp),
            &s.force,
            &s.torque,
        );
        acc += out.v.x;
    }
    (black_box(acc), g)
}

#[library_benchmark]
#[bench::batch(guided())]
fn beta_analytic_gradient(g: Guided) -> (f64, Guided) {
    let mut acc = 0.0;
    for (s, k) in g.states.iter().zip(&g.kins) {
        let b = beta::gradient_analytic(black_box(&k.tcp), &k.jacobian, &s.target).unwrap();
        acc += b.grad[0];
    }
    (black_box(acc), g)
}

fn problems() -> Vec<QpProblem<7, 6>> {
    pipeline_problems(BATCH, false)
}

#[library_benchmark]
#[bench::batch(problems())]
fn goldfarb_idnani_cold(probs: Vec<QpProblem<7, 6>>) -> (f64, Vec<QpProblem<7, 6>>) {
    let mut solver = GoldfarbIdnani::<7, 6>::new(
        GoldfarbIdnaniSettings::control_loop()
            .warm_start(false)
            .measure_time(false),
    );
    let mut acc = 0.0;
    for p in &probs {
        acc += solver.solve(black_box(p)).x[0];
    }
    (black_box(acc), probs)
}

struct Loops {
    loops: Vec<(Controller, Workspace)>,
    states: Vec<IvfState>,
}

fn loops(backend: Backend) -> Loops {
    loops_with(backend, ControlSettings::default())
}

/// The QP step with the analytic Hessian of beta (eq. 14's `Q~`, convexified).
fn hessian_on() -> Loops {
    let mut settings = ControlSettings::default();
    settings.ik.hessian = Hessian::Analytic;
    loops_with(Backend::QP_GOLDFARB_IDNANI, settings)
}

fn loops_with(backend: Backend, ik: ControlSettings) -> Loops {
    let states = active_states(BATCH);
    let loops = states
        .iter()
        .map(|s| {
            let c = controller(s, Scheme::Ivf, backend, ik.clone());
            let ws = c.workspace();
            (c, ws)
        })
        .collect();
    Loops { loops, states }
}

#[library_benchmark]
#[bench::qp_goldfarb_idnani(loops(Backend::QP_GOLDFARB_IDNANI))]
#[bench::qp_goldfarb_idnani_hessian_on(hessian_on())]
#[bench::classical(loops(Backend::CLASSICAL))]
#[bench::qp_clarabel(loops(Backend::QP_CLARABEL))]
fn control_step(mut l: Loops) -> (f64, Loops) {
    let mut acc = 0.0;
    for ((c, ws), s) in l.loops.iter_mut().zip(&l.states) {
        let o = c
            .step(ws, black_box(&s.q), &s.force, &s.torque, SvfMode::Translate)
            .unwrap();
        acc += o.qdot[0];
    }
    (black_box(acc), l)
}

library_benchmark_group!(
    name = pieces;
    benchmarks = fk_jacobian, guidance_evaluate, beta_analytic_gradient, goldfarb_idnani_cold, control_step
);

main!(library_benchmark_groups = pieces);
