//! On 1000+ random I-VF problems (workspace, cone boundary, target, singular configurations;
//! gradient and Hessian options; with and without joint limits) every QP back-end returns the
//! same `qdot`, and our dense solver's KKT residuals are below 1e-9. The default build compares
//! our solver with Clarabel; with feature `osqp`, OSQP too.

use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode};
use ivf_guidance::GuidanceParams;
use ivf_harness::states::{random_state, StateKind};
use ivf_ik::Hessian;
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_qp::{GoldfarbIdnani, QpSolver, QpStatus};
use rand::SeedableRng;

#[test]
fn qp_backends_agree_on_random_ivf_problems() {
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let (mut compared, mut infeasible, mut worst, mut worst_kkt) = (0, 0, 0.0f64, 0.0f64);
    let mut by_kind = [0usize; 4];
    for k in 0..1200 {
        let kind = StateKind::ALL[k % 4];
        let s = random_state(&mut rng, &robot, &params, kind);
        let mut settings = ControlSettings::default();
        settings.beta.gradient = if k % 3 == 0 {
            ivf_guidance::GradientMethod::Numeric
        } else {
            ivf_guidance::GradientMethod::Analytic
        };
        settings.ik.hessian = if k % 5 == 0 {
            Hessian::Analytic
        } else {
            Hessian::Off
        };
        settings.ik.joint_limits = k % 2 == 1;
        settings.beta.k = 0.2 * (1 + k % 7) as f64;
        let mut results = Vec::new();
        // OSQP joins when the build has it (feature `osqp`).
        let backends = [
            Backend::QP_GOLDFARB_IDNANI,
            Backend::QP_CLARABEL,
            Backend::QP_OSQP,
        ];
        for kind_b in backends.into_iter().filter(|b| b.available()) {
            let c = Controller::for_fixture(
                &robot,
                params.clone(),
                &s.start,
                s.target,
                Scheme::Ivf,
                kind_b,
                settings.clone(),
            )
            .unwrap();
            let mut ws = c.workspace();
            let o = c
                .step(&mut ws, &s.q, &s.force, &s.torque, SvfMode::Translate)
                .unwrap();
            results.push((kind_b.name(), o, ws.last_problem().cloned().unwrap()));
        }
        let (_, dense, prob) = &results[0];
        // KKT residuals straight from the solver.
        let sol = GoldfarbIdnani::<7, 6>::default().solve(prob);
        assert_eq!(sol.status, dense.diagnostics.status);
        if sol.status != QpStatus::Solved {
            infeasible += 1;
            for (name, o, _) in &results[1..] {
                assert_ne!(
                    o.diagnostics.status,
                    QpStatus::Solved,
                    "problem {k} ({kind:?}): dense says {:?}, {name} solved",
                    sol.status
                );
            }
            continue;
        }
        // Residuals relative to the data they are made of (as OSQP scales its criteria):
        // primal by the bounds, dual by |q| and |P x|, complementarity by |y| |x|.
        let r = sol.residuals;
        let bound = 1.0 + prob.l.amax().max(prob.u.amax());
        let px = 1.0 + prob.q.amax() + (prob.p * sol.x).amax();
        let yx = (1.0 + sol.y.amax().max(sol.z.amax())) * (1.0 + sol.x.amax());
        let kkt = (r.primal / bound)
            .max(r.dual / px)
            .max(r.complementarity / yx);
        assert!(kkt < 1e-9, "problem {k}: dense KKT {:?} x {:?}", r, sol.x);
        worst_kkt = worst_kkt.max(kkt);
        let scale = dense.qdot.amax().max(1.0);
        for (name, o, _) in &results[1..] {
            assert_eq!(
                o.diagnostics.status,
                QpStatus::Solved,
                "problem {k} ({kind:?}): {name}"
            );
            let diff = (o.qdot - dense.qdot).amax() / scale;
            assert!(
                diff < 1e-6,
                "problem {k} ({kind:?}): {name} differs by {diff:e}\n dense {:?}\n {name} {:?}",
                dense.qdot,
                o.qdot
            );
            worst = worst.max(diff);
        }
        compared += 1;
        by_kind[k % 4] += 1;
    }
    eprintln!("compared {compared} (by kind {by_kind:?}), infeasible for all {infeasible}; worst relative qdot diff {worst:.2e}; worst dense KKT {worst_kkt:.2e}");
    assert!(compared >= 1000, "only {compared} solved problems compared");
    assert!(
        Backend::QP_CLARABEL.available(),
        "at least two back-ends compared"
    );
}
