//! Every solver returns the same solution on random feasible QPs, and an error status on
//! infeasible or non-convex ones.

use ivf_qp::{ClarabelSettings, ClarabelSolver, GoldfarbIdnani, QpSolver, QpStatus};
#[cfg(feature = "osqp")]
use ivf_qp::{OsqpSettings, OsqpSolver};
use ivf_testkit::qp::{random_problem, Rng};

#[test]
fn solvers_agree_on_random_problems() {
    let mut rng = Rng(7);
    let mut dense = GoldfarbIdnani::<7, 6>::default();
    // OSQP joins when the build has it (feature `osqp`).
    let mut others: Vec<(&str, Box<dyn QpSolver<7, 6>>)> = vec![(
        "clarabel",
        Box::new(ClarabelSolver::<7, 6>::new(ClarabelSettings::default())),
    )];
    #[cfg(feature = "osqp")]
    others.push((
        "osqp",
        Box::new(OsqpSolver::<7, 6>::new(OsqpSettings::validation())),
    ));
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..1000 {
        let prob = random_problem(&mut rng, k % 2 == 1);
        let d = dense.solve(&prob);
        assert_eq!(d.status, QpStatus::Solved, "problem {k}");
        assert!(
            d.residuals.primal < 1e-9
                && d.residuals.dual < 1e-9
                && d.residuals.complementarity < 1e-9,
            "problem {k}: {:?}",
            d.residuals
        );
        let scale = d.x.amax().max(1.0);
        for (name, solver) in &mut others {
            let other = solver.solve(&prob);
            let name = *name;
            assert_eq!(other.status, QpStatus::Solved, "{name} on problem {k}");
            let diff = (other.x - d.x).amax() / scale;
            assert!(diff < 1e-6, "{name} differs by {diff:e} on problem {k}");
            if name == "clarabel" {
                worst.0 = worst.0.max(diff)
            } else {
                worst.1 = worst.1.max(diff)
            }
        }
        worst.2 = worst.2.max(d.residuals.dual.max(d.residuals.primal));
    }
    eprintln!(
        "worst relative diff: clarabel {:.2e}, osqp {:.2e}; worst dense KKT residual {:.2e}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn warm_start_gives_the_cold_answer() {
    let mut rng = Rng(11);
    let mut warm = GoldfarbIdnani::<7, 6>::default();
    let mut cold =
        GoldfarbIdnani::<7, 6>::new(ivf_qp::GoldfarbIdnaniSettings::default().warm_start(false));
    let base = random_problem(&mut rng, true);
    // The warm start verifies the previous active set by one KKT solve (reported as one
    // iteration); both outcomes must occur here, and both must give the cold answer.
    let (mut kept, mut rejected) = (0, 0);
    let mut check = |k: usize, prob: &ivf_qp::QpProblem<7, 6>| {
        let (w, c) = (warm.solve(prob), cold.solve(prob));
        assert_eq!(
            (w.status, c.status),
            (QpStatus::Solved, QpStatus::Solved),
            "{k}"
        );
        let scale = c.x.amax().max(1.0);
        assert!((w.x - c.x).amax() < 1e-10 * scale, "step {k}: x");
        let mscale = c.y.amax().max(c.z.amax()).max(1.0);
        assert!(
            (w.y - c.y).amax() < 1e-8 * mscale,
            "step {k}: y {} vs {}",
            w.y,
            c.y
        );
        assert!(
            (w.z - c.z).amax() < 1e-8 * mscale,
            "step {k}: z {} vs {}",
            w.z,
            c.z
        );
        let r = w.residuals;
        assert!(
            r.primal < 1e-9 && r.dual < 1e-9 && r.complementarity < 1e-9,
            "step {k}: {r:?}"
        );
        if w.iterations == 1 && c.iterations > 1 {
            kept += 1;
        } else {
            rejected += 1;
        }
    };
    for k in 0..300 {
        // A slowly drifting sequence, as in a control loop.
        let mut prob = base.clone();
        let t = k as f64 * 0.01;
        prob.q += nalgebra::SVector::<f64, 7>::from_fn(|i, _| (t + i as f64).sin() * 0.5);
        check(k, &prob);
    }
    // Unrelated problems one after the other: the guess is mostly wrong.
    for k in 0..300 {
        check(300 + k, &random_problem(&mut rng, k % 2 == 1));
    }
    assert!(
        kept > 100 && rejected > 100,
        "kept {kept}, rejected {rejected}"
    );
}

#[test]
fn infeasible_and_nonconvex_are_never_solved() {
    let mut rng = Rng(3);
    #[allow(unused_mut)]
    let mut solvers: Vec<Box<dyn QpSolver<7, 6>>> = vec![
        Box::new(GoldfarbIdnani::<7, 6>::default()),
        Box::new(ClarabelSolver::<7, 6>::new(ClarabelSettings::default())),
    ];
    #[cfg(feature = "osqp")]
    solvers.push(Box::new(
        OsqpSolver::<7, 6>::new(OsqpSettings::validation()),
    ));
    for mut s in solvers {
        for k in 0..50 {
            let mut prob = random_problem(&mut rng, true);
            match k % 3 {
                // Row 0 equal to row 3 with another right-hand side.
                0 => {
                    let r = prob.a.row(0).into_owned();
                    prob.a.set_row(3, &r);
                    prob.l[3] = prob.l[0] + 1.0;
                    prob.u[3] = prob.l[3];
                }
                // Bounds that exclude every point of the equality rows' affine set... via x0 bounds.
                1 => {
                    prob.lb[0] = 5.0;
                    prob.ub[0] = 6.0;
                    prob.a.fill_row(0, 0.0);
                    prob.a[(0, 0)] = 1.0;
                    prob.l[0] = 0.0;
                    prob.u[0] = 0.0;
                }
                _ => prob.p[(2, 2)] = -3.0 - prob.p.amax() * 10.0,
            }
            let sol = s.solve(&prob);
            assert_ne!(
                sol.status,
                QpStatus::Solved,
                "{} solved bad problem {k} (case {})",
                s.name(),
                k % 3
            );
        }
    }
}

/// Solvers that always reflect and always rotate in their adds.
fn reflect_and_rotate() -> (GoldfarbIdnani<7, 6>, GoldfarbIdnani<7, 6>) {
    use ivf_qp::GoldfarbIdnaniSettings as S;
    (
        GoldfarbIdnani::new(S::default().reflect_max_spread(f64::INFINITY)),
        GoldfarbIdnani::new(S::default().reflect_max_spread(0.0)),
    )
}

/// `a.x` equals `b.x` to 1e-7 relative (absolute below 1e-6).
fn assert_same_x(k: usize, a: &ivf_qp::QpSolution<7, 6>, b: &ivf_qp::QpSolution<7, 6>) {
    let scale = b.x.amax().max(1e-6);
    assert!(
        (a.x - b.x).amax() < 1e-7 * scale,
        "problem {k}: {} vs {}",
        a.x,
        b.x
    );
}

/// The two ways an add folds `d = J'n` into `R` (one reflector, or Givens rotations) give the
/// same answer, on well- and ill-conditioned `P`; the default choice keeps the refined KKT
/// residuals below 1e-9 on both.
#[test]
fn reflect_and_rotate_adds_agree() {
    let mut rng = Rng(23);
    let (mut reflect, mut rotate) = reflect_and_rotate();
    let mut default = GoldfarbIdnani::<7, 6>::default();
    for k in 0..400 {
        let mut prob = random_problem(&mut rng, k % 2 == 1);
        if k % 4 >= 2 {
            // Scale the variables over three decades: cond(P) up to about 1e8.
            let d = nalgebra::SVector::<f64, 7>::from_fn(|i, _| 10f64.powf(i as f64 / 2.0));
            prob.p = nalgebra::SMatrix::from_diagonal(&d)
                * prob.p
                * nalgebra::SMatrix::from_diagonal(&d);
            prob.q = prob.q.component_mul(&d);
        }
        let (a, b, c) = (
            reflect.solve(&prob),
            rotate.solve(&prob),
            default.solve(&prob),
        );
        assert_eq!(
            (a.status, b.status),
            (QpStatus::Solved, QpStatus::Solved),
            "{k}"
        );
        assert_same_x(k, &a, &b);
        let r = c.residuals;
        let rscale = 1.0 + prob.p.amax() * c.x.amax() + prob.q.amax();
        assert!(
            r.primal < 1e-9 && r.dual < 1e-9 * rscale,
            "problem {k}: {r:?} (scale {rscale:e})"
        );
    }
}

/// Far from unit scale the reflector's scaled product `|d_2| s tail` leaves the normal range and
/// the add falls back to rotations: the outcome is the same as rotating throughout (at these
/// scales the solver's absolute thresholds may call a problem infeasible, both ways alike).
#[test]
fn reflect_falls_back_to_rotations_far_from_unit_scale() {
    let mut rng = Rng(31);
    let (mut reflect, mut rotate) = reflect_and_rotate();
    let mut solved = 0;
    for k in 0..40 {
        let mut prob = random_problem(&mut rng, k % 2 == 1);
        // P and q scaled together keep x; d = J'n scales by 1/sqrt(scale), so |d|^4 leaves the
        // range of f64 below 1e-154 and above 1e154.
        let scale = if k % 2 == 0 { 1e-160 } else { 1e160 };
        prob.p *= scale;
        prob.q *= scale;
        let (a, b) = (reflect.solve(&prob), rotate.solve(&prob));
        assert_eq!(a.status, b.status, "problem {k}");
        assert!(a.x.iter().all(|v| v.is_finite()), "problem {k}: {}", a.x);
        if a.status == QpStatus::Solved {
            solved += 1;
            assert_same_x(k, &a, &b);
        }
    }
    assert!(solved > 0, "no problem solved at these scales");
}
