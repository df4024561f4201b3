//! Shared inputs for the benchmarks, all drawn with the workspace's one state generator
//! (`ivf_harness::states`) and run through the one controller (`ivf_control`), so that a benchmark
//! times exactly what the control loop runs.

pub mod report;

use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode};
use ivf_guidance::GuidanceParams;
use ivf_harness::states::{random_state, IvfState, StateKind};
use ivf_ik::BetaTermState;
use ivf_kinematics::{kuka_lbr_med7_r800, Q7};
use ivf_qp::QpProblem;
use rand::SeedableRng;

/// Seed of every benchmark input.
pub const SEED: u64 = 42;

/// A controller for `state`'s fixture.
pub fn controller(
    state: &IvfState,
    scheme: Scheme,
    backend: Backend,
    settings: ControlSettings,
) -> Controller {
    Controller::for_fixture(
        &kuka_lbr_med7_r800(),
        GuidanceParams::default(),
        &state.start,
        state.target,
        scheme,
        backend,
        settings,
    )
    .expect("drawn fixtures are valid and the back-end is in this build")
}

/// The default settings with joint-limit bounds on or off.
pub fn with_joint_limits(joint_limits: bool) -> ControlSettings {
    let mut s = ControlSettings::default();
    s.ik.joint_limits = joint_limits;
    s
}

/// General states where the beta term acts (contact, beta and its gradient defined), drawn
/// from [`SEED`]: the states the I-VF step is built for. An endless stream.
pub fn active_stream() -> impl Iterator<Item = IvfState> {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SEED);
    std::iter::repeat_with(move || random_state(&mut rng, &robot, &params, StateKind::General))
        .filter(|s| {
            let c = controller(
                s,
                Scheme::Ivf,
                Backend::CLASSICAL,
                ControlSettings::default(),
            );
            let o = c.step(
                &mut c.workspace(),
                &s.q,
                &s.force,
                &s.torque,
                SvfMode::Translate,
            );
            o.is_ok_and(|o| o.diagnostics.beta_term == BetaTermState::Active)
        })
}

/// The first `n` states of [`active_stream`].
pub fn active_states(n: usize) -> Vec<IvfState> {
    active_stream().take(n).collect()
}

/// `n` joint configurations of [`active_states`].
pub fn sample_configurations(n: usize) -> Vec<Q7> {
    active_states(n).into_iter().map(|s| s.q).collect()
}

/// The QPs of the first `n` states of [`active_stream`] whose QP is solvable, with or without
/// joint limits: the problems the control loop solves.
pub fn pipeline_problems(n: usize, joint_limits: bool) -> Vec<QpProblem<7, 6>> {
    let ik = with_joint_limits(joint_limits);
    active_stream()
        .filter_map(|s| {
            let c = controller(&s, Scheme::Ivf, Backend::QP_GOLDFARB_IDNANI, ik.clone());
            let mut ws = c.workspace();
            let o = c
                .step(&mut ws, &s.q, &s.force, &s.torque, SvfMode::Translate)
                .ok()?;
            o.diagnostics
                .status
                .is_solved()
                .then(|| ws.last_problem().cloned())?
        })
        .take(n)
        .collect()
}

/// `n` consecutive QPs of a closed-loop run (`q += qdot T`, Goldfarb-Idnani back-end) under the
/// constant wrench of the first active state: the sequence a warm start is meant for.
pub fn trajectory_problems(n: usize, joint_limits: bool) -> Vec<QpProblem<7, 6>> {
    let ik = with_joint_limits(joint_limits);
    let period = ik.control_loop.period;
    let s = active_states(1)[0];
    let c = controller(&s, Scheme::Ivf, Backend::QP_GOLDFARB_IDNANI, ik);
    let mut ws = c.workspace();
    let mut q = s.q;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let o = c
            .step(&mut ws, &q, &s.force, &s.torque, SvfMode::Translate)
            .expect("finite state");
        out.push(ws.last_problem().expect("a QP back-end").clone());
        q += o.qdot * period;
    }
    out
}
