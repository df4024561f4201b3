//! Properties of one control step through the controller: no contact no motion, what the
//! back-ends report on hard states (singular, 400 N pushes, Hessian on), no allocation.

use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode};
use ivf_guidance::GuidanceParams;
use ivf_harness::states::{random_states, IvfState};
use ivf_ik::{BetaTermState, Hessian};
use ivf_kinematics::{kuka_lbr_med7_r800, Q7};
use ivf_qp::QpStatus;
use ivf_testkit::alloc::{count_allocations, CountingAllocator};
use nalgebra::Vector3;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn available() -> Vec<Backend> {
    Backend::ALL.into_iter().filter(|b| b.available()).collect()
}

fn controller(s: &IvfState, backend: Backend, settings: ControlSettings) -> Controller {
    Controller::for_fixture(
        &kuka_lbr_med7_r800(),
        GuidanceParams::default(),
        &s.start,
        s.target,
        Scheme::Ivf,
        backend,
        settings,
    )
    .unwrap()
}

#[test]
fn no_contact_no_motion() {
    let robot = kuka_lbr_med7_r800();
    let zero = Vector3::zeros();
    for s in random_states(9, 100, &robot, &GuidanceParams::default()) {
        for kind in available() {
            let c = controller(&s, kind, ControlSettings::default());
            let o = c
                .step(&mut c.workspace(), &s.q, &zero, &zero, SvfMode::Translate)
                .unwrap();
            assert_eq!(o.diagnostics.beta_term, BetaTermState::NoContact);
            assert!(o.qdot.amax() < 1e-12, "{kind}: {:?}", o.qdot);
        }
    }
}

/// On hard states every back-end either solves, and then meets the task rows (within what the
/// velocity scaling leaves), or reports a failure and commands zero; the QP back-ends agree on
/// which problems they solve.
#[test]
fn hard_states_are_solved_or_reported() {
    let robot = kuka_lbr_med7_r800();
    let mut states = random_states(10, 400, &robot, &GuidanceParams::default());
    for (k, s) in states.iter_mut().enumerate() {
        if k % 10 == 0 {
            s.q = Q7::zeros(); // exactly singular
        }
        s.force *= 20.0; // pushes up to 400 N
    }
    let kinds = available();
    let mut solved = vec![0usize; kinds.len()];
    let mut failed_off_singular = vec![0usize; kinds.len()];
    let mut scaled = vec![0usize; kinds.len()];
    for (k, s) in states.iter().enumerate() {
        let mut ik = ControlSettings::default();
        ik.ik.hessian = if k % 2 == 0 {
            Hessian::Analytic
        } else {
            Hessian::Off
        };
        ik.beta.k = 5.0;
        let mut qp_solved = Vec::new();
        for (i, &kind) in kinds.iter().enumerate() {
            let c = controller(s, kind, ik.clone());
            let o = c
                .step(
                    &mut c.workspace(),
                    &s.q,
                    &s.force,
                    &s.torque,
                    SvfMode::Translate,
                )
                .unwrap();
            let d = &o.diagnostics;
            if d.status.is_solved() {
                solved[i] += 1;
                assert!(
                    d.velocity_scale > 0.0 && d.velocity_scale <= 1.0,
                    "{kind} {k}"
                );
                if d.velocity_scale < 1.0 {
                    scaled[i] += 1;
                } else if kind.is_qp() {
                    // Unscaled QP solutions meet the equality rows to solver precision.
                    let scale = 1.0 + o.guidance.v.norm() + o.guidance.omega.norm();
                    assert!(d.equality_residual < 1e-6 * scale, "{kind} {k}: {d:?}");
                }
            } else {
                failed_off_singular[i] += (k % 10 != 0) as usize;
                assert_eq!(o.qdot, Q7::zeros(), "{kind} {k}: a failure commands zero");
                assert_eq!(d.velocity_scale, 0.0);
            }
            if kind.is_qp() {
                qp_solved.push((kind, d.status == QpStatus::Solved));
            }
        }
        let (ref_kind, ref_ok) = qp_solved[0];
        for &(kind, ok) in &qp_solved[1..] {
            // OSQP at eps 1e-9 may stop short of a solution the others find; it never solves
            // one that they report infeasible.
            if kind == Backend::QP_OSQP {
                assert!(
                    !ok || ref_ok,
                    "{kind} solved problem {k}, {ref_kind} did not"
                );
            } else {
                assert_eq!(ok, ref_ok, "problem {k}: {kind} vs {ref_kind}");
            }
        }
    }
    eprintln!(
        "backends {kinds:?}: solved {solved:?} of {}, velocity-scaled {scaled:?}",
        states.len()
    );
    // The classical projector never fails on finite input. Without joint limits the QP rows are
    // feasible wherever J_m has full row rank, so the Goldfarb-Idnani solver may fail only at
    // the exactly singular tenth of the states (q = 0, where the equality rows are dependent).
    assert_eq!(solved[0], states.len(), "classical");
    assert_eq!(
        failed_off_singular[1], 0,
        "qp-goldfarb-idnani off the singular states"
    );
    // 400 N pushes demand more than the joints can do: velocity scaling must be engaged.
    assert!(scaled[0] > 0 && scaled[1] > 0, "{scaled:?}");
}

#[test]
fn goldfarb_idnani_and_classical_steps_do_not_allocate() {
    let robot = kuka_lbr_med7_r800();
    let states = random_states(11, 50, &robot, &GuidanceParams::default());
    let mut hard = ControlSettings::default();
    hard.ik.hessian = Hessian::Analytic;
    hard.ik.joint_limits = true;
    hard.beta.gradient = ivf_guidance::GradientMethod::Numeric;
    for ik in [ControlSettings::default(), hard] {
        for kind in [Backend::QP_GOLDFARB_IDNANI, Backend::CLASSICAL] {
            let set_up: Vec<_> = states
                .iter()
                .map(|s| {
                    let c = controller(s, kind, ik.clone());
                    let ws = c.workspace();
                    (c, ws)
                })
                .collect();
            let mut set_up = set_up;
            let (steps, n) = count_allocations(|| {
                let mut steps = 0;
                for _ in 0..3 {
                    for ((c, ws), s) in set_up.iter_mut().zip(&states) {
                        let o = c
                            .step(ws, &s.q, &s.force, &s.torque, SvfMode::Translate)
                            .unwrap();
                        std::hint::black_box(o);
                        steps += 1;
                    }
                }
                steps
            });
            assert_eq!(steps, 150);
            assert_eq!(n, 0, "{kind} allocated {n} times");
        }
    }
}
