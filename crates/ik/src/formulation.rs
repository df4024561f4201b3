//! The I-VF QP, eq. (12)-(16): `min 1/2 qdot' Q~ qdot + F' qdot` subject to
//! `xdot' - mu B xdot_dmax <= J_m qdot <= xdot' + mu B xdot_dmax` and optional joint limits.

use crate::beta_term::BetaTerm;
use crate::eigen::SymmetricEigen7;
use crate::settings::{BackendSettings, BetaTermSettings, MuRule};
use ivf_guidance::force::boundary_gain;
use ivf_guidance::GuidanceOutput;
use ivf_kinematics::{express_in_to, KinematicsData, Robot7, Q7};
use ivf_qp::QpProblem;
use nalgebra::{SMatrix, SymmetricEigen, Vector6};

/// Rows of `J_m` that are equalities: `v_eta` and the three angular rows (eq. 16, `B`).
pub const EQUALITY_ROWS: [usize; 4] = [0, 3, 4, 5];
/// Rows of `J_m` with intervals: `v_delta`, `v_h`.
pub const INTERVAL_ROWS: [usize; 2] = [1, 2];

/// The task rows in the guidance frame: `J_m`, `xdot_vf'` and the interval half-widths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskRows {
    /// `J_m = blkdiag(R_vf', R_vf') J`, eq. (10).
    pub jm: SMatrix<f64, 6, 7>,
    /// `xdot_vf' = blkdiag(R_vf', R_vf') xdot_vf`.
    pub xdot: Vector6<f64>,
    /// `mu` of eq. (13) (the symmetric rule's value).
    pub mu: f64,
    /// Lower bounds of `J_m qdot`.
    pub lower: Vector6<f64>,
    /// Upper bounds of `J_m qdot`.
    pub upper: Vector6<f64>,
}

impl TaskRows {
    /// All rows zero (a back-end's state before its first step).
    pub fn zeros() -> Self {
        Self {
            jm: SMatrix::zeros(),
            xdot: Vector6::zeros(),
            mu: 0.0,
            lower: Vector6::zeros(),
            upper: Vector6::zeros(),
        }
    }

    /// Build the rows for a guidance output and Jacobian. The delta/h intervals exist for the
    /// beta adjustment only, so their width is `xdot_dmax` times the beta term's weight: with the
    /// term inactive they close (`xdot_vf` is tracked exactly: a scheme without beta term, or an
    /// operator not in contact, gets exactly the fixture's velocity), and they narrow with its
    /// fade near the target (an open interval lets the minimum-norm `qdot` drift off the
    /// fixture's velocity even without a gradient).
    #[inline(always)]
    pub fn new(
        settings: &BetaTermSettings,
        out: &GuidanceOutput,
        kin: &KinematicsData<7>,
        beta_weight: f64,
    ) -> Self {
        let mut rows = Self::zeros();
        rows.update(settings, out, kin, beta_weight);
        rows
    }

    /// [`Self::new`] in place (a back-end's rows at every step: `J_m` written where it stays,
    /// not built aside and copied).
    #[inline(always)]
    pub fn update(
        &mut self,
        settings: &BetaTermSettings,
        out: &GuidanceOutput,
        kin: &KinematicsData<7>,
        beta_weight: f64,
    ) {
        let r = out.frame.rotation();
        express_in_to(&r, &kin.jacobian, &mut self.jm);
        let v = r.transpose() * out.v;
        let w = r.transpose() * out.omega;
        let xdot = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        let f = &out.frame;
        let outward = xdot[1] < 0.0;
        let mu = boundary_gain(f.radius, f.dist_axis, settings.mu_eps, outward);
        let width = settings.xdot_dmax * beta_weight;
        let (mut lower, mut upper) = (xdot, xdot);
        match settings.mu_rule {
            MuRule::Symmetric => {
                for i in INTERVAL_ROWS {
                    lower[i] -= mu * width;
                    upper[i] += mu * width;
                }
            }
            MuRule::OneSided => {
                let g = boundary_gain(f.radius, f.dist_axis, settings.mu_eps, true);
                lower[1] -= g * width;
                upper[1] += width;
                lower[2] -= g * width;
                upper[2] += g * width;
            }
        }
        self.xdot = xdot;
        self.mu = mu;
        self.lower = lower;
        self.upper = upper;
    }

    /// Largest violation of the equality rows by `qdot`.
    pub fn equality_residual(&self, qdot: &Q7) -> f64 {
        let t = self.jm * qdot;
        EQUALITY_ROWS
            .iter()
            .map(|&i| (t[i] - self.xdot[i]).abs())
            .fold(0.0, f64::max)
    }

    /// Smallest distance of the delta/h rows from their bounds (negative: violated).
    pub fn bound_margin(&self, qdot: &Q7) -> f64 {
        let t = self.jm * qdot;
        INTERVAL_ROWS
            .iter()
            .map(|&i| (t[i] - self.lower[i]).min(self.upper[i] - t[i]))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Joint-velocity bounds from velocity limits and the position limits reached within one period.
pub fn joint_velocity_bounds(robot: &Robot7, q: &Q7, period: f64) -> (Q7, Q7) {
    let vmax = robot.velocity_limits();
    let mut lb = Q7::zeros();
    let mut ub = Q7::zeros();
    for i in 0..7 {
        lb[i] = (-vmax[i]).max((robot.lower()[i] - q[i]) / period);
        ub[i] = vmax[i].min((robot.upper()[i] - q[i]) / period);
        // Beyond a limit: allow motion back only.
        if lb[i] > ub[i] {
            if q[i] > robot.upper()[i] {
                (lb[i], ub[i]) = (-vmax[i], 0.0);
            } else {
                (lb[i], ub[i]) = (0.0, vmax[i]);
            }
        }
    }
    (lb, ub)
}

/// What convexification did to `Q~`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Convexification {
    /// Whether eigenvalues were clipped.
    pub clipped: bool,
    /// Smallest eigenvalue of `Q~` before clipping (computed only when the eigendecomposition
    /// runs: the Cholesky test failed, or was skipped for a diagonal entry below the floor).
    pub min_eigenvalue: Option<f64>,
}

/// Make `p` positive definite with eigenvalues at least `floor`: Gershgorin's bound first (every
/// eigenvalue is at least `min_i (p_ii - sum_j!=i |p_ij|)`: with the Hessian term a small
/// perturbation of a diagonal `Q`, this settles most steps in 49 additions), then a Cholesky test
/// (skipped when a diagonal entry is below the floor), eigenvalue clipping only when that fails.
pub fn convexify(p: &mut SMatrix<f64, 7, 7>, floor: f64) -> Convexification {
    // One pass over the columns (`p` is symmetric: column sums are row sums): Gershgorin's
    // bound, the smallest diagonal entry, and finiteness (a NaN or infinity makes its column's
    // sum non-finite).
    let (mut gershgorin, mut min_diagonal, mut finite) = (f64::INFINITY, f64::INFINITY, true);
    for (i, col) in p.as_slice().chunks_exact(7).enumerate() {
        let abs_sum: f64 = col.iter().map(|v| v.abs()).sum();
        let d = col[i];
        gershgorin = gershgorin.min(d - (abs_sum - d.abs()));
        min_diagonal = min_diagonal.min(d);
        finite &= abs_sum.is_finite();
    }
    if gershgorin >= floor {
        return Convexification::default();
    }
    // A non-finite entry is left for the QP solver to reject.
    if !finite {
        return Convexification::default();
    }
    // The smallest eigenvalue is at most the smallest diagonal entry: below the floor, the
    // Cholesky test would fail anyway (near the target it does on most steps).
    if min_diagonal >= floor {
        let shifted = *p - SMatrix::<f64, 7, 7>::identity() * floor;
        if shifted.cholesky().is_some() {
            return Convexification::default();
        }
    }
    match SymmetricEigen7::new(p) {
        Some(eig) => raise_to_floor(p, floor, &eig.eigenvalues, |i| eig.eigenvector(i)),
        None => clip_by_nalgebra(p, floor),
    }
}

/// [`convexify`]'s clipping through nalgebra's decomposition (bounded), should ours not
/// converge within its bound: not seen in any test, kept so that a step can never loop.
#[cold]
fn clip_by_nalgebra(p: &mut SMatrix<f64, 7, 7>, floor: f64) -> Convexification {
    let Some(eig) = SymmetricEigen::try_new(*p, f64::EPSILON, 1000) else {
        return Convexification::default();
    };
    raise_to_floor(p, floor, &eig.eigenvalues, |i| {
        eig.eigenvectors.column(i).into_owned()
    })
}

/// Raise only the eigenvalues of `p` below the floor, `p += (floor - l) v v'`: one or two
/// rank-one updates instead of rebuilding `V diag V'`, and the rest of `p` stays as it was.
fn raise_to_floor(
    p: &mut SMatrix<f64, 7, 7>,
    floor: f64,
    eigenvalues: &Q7,
    eigenvector: impl Fn(usize) -> Q7,
) -> Convexification {
    for (i, &l) in eigenvalues.iter().enumerate() {
        if l < floor {
            let v = eigenvector(i);
            let u = v * (floor - l);
            for c in 0..7 {
                for r in 0..7 {
                    p[(r, c)] += u[r] * v[c];
                }
            }
        }
    }
    *p = (*p + p.transpose()) * 0.5;
    Convexification {
        clipped: true,
        min_eigenvalue: Some(eigenvalues.min()),
    }
}

/// Build the QP of eq. (14)-(16) into `qp`. Returns what convexification did.
pub fn build_qp(
    settings: &BackendSettings,
    robot: &Robot7,
    q: &Q7,
    rows: &TaskRows,
    term: &BetaTerm,
    qp: &mut QpProblem<7, 6>,
) -> Convexification {
    // Q~ = Q - (k/T) T^2 H phi = Q - T (k H phi);  F = -(k/T) T grad phi = -(k grad phi).
    // With the Hessian off `k H phi` is zero: `Q~ = Q` (the same bits, without 49 products).
    let (ik, period) = (&settings.ik, settings.control_loop.period);
    qp.p = SMatrix::from_diagonal(&Q7::from(ik.q_weight));
    let conv = if ik.hessian.is_on() {
        qp.p -= term.hess * period;
        convexify(&mut qp.p, ik.eigenvalue_floor())
    } else {
        Convexification::default()
    };
    qp.q = -term.grad;
    qp.a = rows.jm;
    qp.l = rows.lower;
    qp.u = rows.upper;
    if ik.joint_limits {
        (qp.lb, qp.ub) = joint_velocity_bounds(robot, q, period);
    } else {
        qp.lb = Q7::from_element(f64::NEG_INFINITY);
        qp.ub = Q7::from_element(f64::INFINITY);
    }
    conv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convexify_clips_only_when_needed() {
        let mut p = SMatrix::<f64, 7, 7>::identity();
        assert!(!convexify(&mut p, 1e-6).clipped);
        p[(3, 3)] = -0.5;
        p[(3, 4)] = 0.2;
        p[(4, 3)] = 0.2;
        let c = convexify(&mut p, 1e-6);
        assert!(c.clipped && c.min_eigenvalue.unwrap() < -0.5);
        assert!(p.cholesky().is_some());
        assert!(SymmetricEigen::new(p).eigenvalues.min() >= 1e-6 - 1e-12);
        // Positive definite but not diagonally dominant (eigenvalues 0.7 and 2.8): Gershgorin's
        // bound (-0.8) cannot show it, the Cholesky test does, and the matrix is left alone.
        let mut p = SMatrix::<f64, 7, 7>::from_fn(|i, j| if i == j { 1.0 } else { 0.3 });
        let before = p;
        assert!(!convexify(&mut p, 1e-6).clipped);
        assert_eq!(p, before);
    }

    /// A non-finite `Q~` is passed on unchanged (the solver rejects it as invalid input).
    #[test]
    fn convexify_clips_what_each_of_its_tests_lets_through() {
        let floor = 0.1;
        let min_eig = |p: &SMatrix<f64, 7, 7>| SymmetricEigen::new(*p).eigenvalues.min();
        // Diagonal with one entry below the floor: Gershgorin's bound is that entry.
        let mut p = SMatrix::<f64, 7, 7>::identity();
        p[(2, 2)] = 0.01;
        let c = convexify(&mut p, floor);
        assert!(c.clipped && (c.min_eigenvalue.unwrap() - 0.01).abs() < 1e-12);
        assert!((min_eig(&p) - floor).abs() < 1e-12 && (p[(2, 2)] - floor).abs() < 1e-12);
        // A large diagonal with a nearly equal coupling: eigenvalues 0.05 and 19.95 in the
        // block. Every diagonal entry is far above the floor, so only the eigenvalues show it.
        let mut p = SMatrix::<f64, 7, 7>::identity() * 10.0;
        (p[(0, 1)], p[(1, 0)]) = (9.95, 9.95);
        let before = p;
        let c = convexify(&mut p, floor);
        assert!(c.clipped && (c.min_eigenvalue.unwrap() - 0.05).abs() < 1e-12);
        assert!((min_eig(&p) - floor).abs() < 1e-12);
        // Only the clipped eigenvalue moved: p + (floor - 0.05) v v', v = (1, -1)/sqrt 2.
        let mut want = before;
        let d = (floor - 0.05) / 2.0;
        want[(0, 0)] += d;
        want[(1, 1)] += d;
        want[(0, 1)] -= d;
        want[(1, 0)] -= d;
        assert!((p - want).amax() < 1e-12, "{}", (p - want).amax());
    }

    #[test]
    fn the_fallback_clipping_agrees_with_the_fast_one() {
        let mut a = SMatrix::<f64, 7, 7>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        a = (a + a.transpose()) * 0.5;
        let (mut fast, mut slow) = (a, a);
        let c_fast = convexify(&mut fast, 0.1);
        let c_slow = clip_by_nalgebra(&mut slow, 0.1);
        assert!(c_fast.clipped && c_slow.clipped);
        assert!((c_fast.min_eigenvalue.unwrap() - c_slow.min_eigenvalue.unwrap()).abs() < 1e-9);
        assert!((fast - slow).amax() < 1e-9, "{}", (fast - slow).amax());
    }

    #[test]
    fn convexify_leaves_a_non_finite_matrix_to_the_solver() {
        let mut p = SMatrix::<f64, 7, 7>::identity() * -1.0;
        p[(2, 4)] = f64::NAN;
        p[(4, 2)] = f64::NAN;
        assert!(!convexify(&mut p, 0.1).clipped);
        assert!(p[(2, 4)].is_nan() && p[(0, 0)] == -1.0);
    }

    /// The rank-one raises equal the full rebuild `V max(L, floor) V'`, on indefinite matrices
    /// shaped like `Q~` near the target (`I` minus a large symmetric term).
    #[test]
    fn convexify_equals_clipping_by_rebuild() {
        use nalgebra::SymmetricEigen;
        for (k, scale) in [1.0, 30.0, 3e3, 1e5].into_iter().enumerate() {
            let g = SMatrix::<f64, 7, 7>::from_fn(|i, j| ((i * 7 + j + 13 * k) as f64).sin());
            let p0 = SMatrix::<f64, 7, 7>::identity() - (g + g.transpose()) * scale;
            let mut p = p0;
            assert!(convexify(&mut p, 0.1).clipped);
            let e = SymmetricEigen::new(p0);
            let d = SMatrix::<f64, 7, 7>::from_diagonal(&e.eigenvalues.map(|l| l.max(0.1)));
            let want = e.eigenvectors * d * e.eigenvectors.transpose();
            let err = (p - want).amax() / want.amax();
            assert!(err < 1e-13, "scale {scale}: relative difference {err:e}");
        }
    }

    /// A guidance output at a real state, then placed `dist_axis` from the axis of a cone of
    /// radius `radius`, with the task velocity `[v'; omega']` in the guidance frame.
    fn output_with(
        radius: f64,
        dist_axis: f64,
        v: [f64; 3],
        w: [f64; 3],
    ) -> (GuidanceOutput, KinematicsData<7>) {
        use ivf_guidance::{beta::PoseToTarget, Guidance, GuidanceParams, GuidanceState, Target};
        use nalgebra::Vector3;
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]);
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(&q, &mut kin);
        let target = Target {
            position: kin.tcp.translation + Vector3::new(0.2, 0.1, -0.2),
            rotation: ivf_kinematics::so3::exp(&Vector3::new(0.1, 0.3, 0.2)) * kin.tcp.rotation,
        };
        let start = kin.tcp.translation + Vector3::new(-0.01, 0.02, 0.0);
        let g = Guidance::new(GuidanceParams::default(), &start, target).unwrap();
        let pose = PoseToTarget::new(&q, &kin, &g.fixture.target);
        let f = Vector3::new(2.0, 1.0, -1.0);
        let mut out = g.evaluate_at(&mut GuidanceState::default(), &pose, &f, &Vector3::zeros());
        out.frame.radius = radius;
        out.frame.dist_axis = dist_axis;
        let r = out.frame.rotation();
        out.v = r * Vector3::from(v);
        out.omega = r * Vector3::from(w);
        (out, kin)
    }

    #[test]
    fn task_rows_are_the_fixture_velocity_in_the_guidance_frame_with_mu_intervals() {
        // eq. (10), (12)-(13): J_m = blkdiag(R', R') J; equality rows at xdot'; delta/h rows
        // within mu B xdot_dmax (times the beta term's weight), by the mu rule.
        let (w, eps) = (0.5, 0.01);
        // Radius 50 mm, |e| = 45 mm, a 10 mm boundary layer: the boundary gain is
        // ((50 - 45) / 10)^2 = 0.25 when moving outward.
        let (out, kin) = output_with(0.05, 0.045, [0.03, -0.02, 0.01], [0.1, -0.2, 0.05]);
        let mut s = BetaTermSettings {
            mu_eps: eps,
            ..BetaTermSettings::default()
        };
        let width = s.xdot_dmax * w;
        let rows = TaskRows::new(&s, &out, &kin, w);
        let r = out.frame.rotation();
        assert!((rows.jm - ivf_kinematics::express_in(&r, &kin.jacobian)).amax() < 1e-15);
        let x = [0.03, -0.02, 0.01, 0.1, -0.2, 0.05];
        for i in 0..6 {
            assert!((rows.xdot[i] - x[i]).abs() < 1e-15, "row {i}");
        }
        for i in EQUALITY_ROWS {
            assert_eq!((rows.lower[i], rows.upper[i]), (rows.xdot[i], rows.xdot[i]));
        }
        let near = |a: f64, b: f64| (a - b).abs() < 1e-15;
        // Symmetric (the paper's): both rows, both sides, mu = 0.25 (moving outward).
        s.mu_rule = MuRule::Symmetric;
        let rows = TaskRows::new(&s, &out, &kin, w);
        assert!(near(rows.mu, 0.25));
        for i in INTERVAL_ROWS {
            assert!(near(rows.lower[i], rows.xdot[i] - 0.25 * width), "row {i}");
            assert!(near(rows.upper[i], rows.xdot[i] + 0.25 * width), "row {i}");
        }
        // One-sided: the delta row narrows only toward the boundary (its negative side).
        s.mu_rule = MuRule::OneSided;
        let rows = TaskRows::new(&s, &out, &kin, w);
        assert!(near(rows.lower[1], rows.xdot[1] - 0.25 * width));
        assert!(near(rows.upper[1], rows.xdot[1] + width));
        assert!(near(rows.lower[2], rows.xdot[2] - 0.25 * width));
        assert!(near(rows.upper[2], rows.xdot[2] + 0.25 * width));
        // Moving inward (v_delta > 0): the symmetric mu is 1, the one-sided rule still narrows.
        let (out_in, _) = output_with(0.05, 0.045, [0.03, 0.02, 0.01], [0.1, -0.2, 0.05]);
        s.mu_rule = MuRule::Symmetric;
        let rows = TaskRows::new(&s, &out_in, &kin, w);
        assert_eq!(rows.mu, 1.0);
        assert!(near(rows.upper[1], rows.xdot[1] + width));
        s.mu_rule = MuRule::OneSided;
        let rows = TaskRows::new(&s, &out_in, &kin, w);
        assert!(near(rows.lower[1], rows.xdot[1] - 0.25 * width));
        // The beta term off (weight 0): the intervals close.
        let rows = TaskRows::new(&s, &out, &kin, 0.0);
        assert_eq!(rows.lower, rows.xdot);
        assert_eq!(rows.upper, rows.xdot);
    }

    #[test]
    fn no_velocity_across_the_axis_is_not_outward() {
        use nalgebra::Vector3;
        let (mut out, kin) = output_with(0.05, 0.045, [0.0; 3], [0.0; 3]);
        (out.frame.eta, out.frame.delta, out.frame.h) = (Vector3::x(), Vector3::y(), Vector3::z());
        out.v = Vector3::new(0.03, 0.0, 0.01);
        let s = BetaTermSettings {
            mu_rule: MuRule::Symmetric,
            mu_eps: 0.01,
            ..BetaTermSettings::default()
        };
        assert_eq!(TaskRows::new(&s, &out, &kin, 1.0).mu, 1.0);
        out.v.y = -1e-12;
        assert!((TaskRows::new(&s, &out, &kin, 1.0).mu - 0.25).abs() < 1e-9);
    }

    #[test]
    fn residual_and_margin_measure_the_rows_at_qdot() {
        let mut rows = TaskRows::zeros();
        for i in 0..6 {
            rows.jm[(i, i)] = 1.0;
        }
        rows.xdot = Vector6::new(0.1, 0.2, -0.3, 0.4, 0.5, -0.6);
        rows.lower = rows.xdot - Vector6::new(0.0, 0.05, 0.02, 0.0, 0.0, 0.0);
        rows.upper = rows.xdot + Vector6::new(0.0, 0.01, 0.04, 0.0, 0.0, 0.0);
        let mut qdot = Q7::zeros();
        qdot.fixed_rows_mut::<6>(0).copy_from(&rows.xdot);
        qdot[6] = 9.0; // no row reads joint 7
        assert_eq!(rows.equality_residual(&qdot), 0.0);
        assert!((rows.bound_margin(&qdot) - 0.01).abs() < 1e-15);
        qdot[3] += 0.07;
        qdot[5] -= 0.02;
        assert!((rows.equality_residual(&qdot) - 0.07).abs() < 1e-15);
        qdot[1] += 0.03; // 0.02 beyond the upper bound of the delta row
        assert!((rows.bound_margin(&qdot) + 0.02).abs() < 1e-15);
        qdot[1] = rows.xdot[1];
        qdot[2] -= 0.015; // 0.005 inside the h row's lower bound
        assert!((rows.bound_margin(&qdot) - 0.005).abs() < 1e-15);
    }

    #[test]
    fn build_qp_is_eq_14_to_16() {
        use crate::beta_term::BetaTermState;
        use crate::settings::Hessian;
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let (out, kin) = output_with(0.05, 0.01, [0.03, -0.02, 0.01], [0.1, -0.2, 0.05]);
        let mut settings = BackendSettings::default();
        let rows = TaskRows::new(&settings.beta, &out, &kin, 1.0);
        let grad = Q7::from_column_slice(&[0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7]);
        // A small symmetric k H phi: Q~ = Q - T k H stays positive definite (no clipping).
        let hess = SMatrix::<f64, 7, 7>::from_fn(|r, c| 10.0 / (1.0 + r as f64 + c as f64));
        let term = BetaTerm {
            state: BetaTermState::Active,
            beta: Some(1.0),
            grad,
            hess,
            weight: 1.0,
        };
        let q = Q7::from_column_slice(&[0.2, 0.6, -0.3, -1.3, 0.4, 0.7, 0.1]);
        let mut qp = QpProblem::new(
            SMatrix::zeros(),
            Q7::zeros(),
            SMatrix::zeros(),
            Vector6::zeros(),
            Vector6::zeros(),
        );
        (qp.lb, qp.ub) = (Q7::zeros(), Q7::zeros());
        let conv = build_qp(&settings, &robot, &q, &rows, &term, &mut qp);
        let w = SMatrix::<f64, 7, 7>::from_diagonal(&Q7::from(settings.ik.q_weight));
        assert_eq!(conv, Convexification::default());
        assert_eq!(qp.p, w);
        assert_eq!(qp.q, -grad);
        assert_eq!((qp.a, qp.l, qp.u), (rows.jm, rows.lower, rows.upper));
        assert!(qp.lb.iter().all(|&v| v == f64::NEG_INFINITY));
        assert!(qp.ub.iter().all(|&v| v == f64::INFINITY));
        settings.ik.hessian = Hessian::Analytic;
        settings.ik.joint_limits = true;
        let period = settings.control_loop.period;
        let conv = build_qp(&settings, &robot, &q, &rows, &term, &mut qp);
        assert!(!conv.clipped);
        assert!((qp.p - (w - hess * period)).amax() < 1e-15);
        let (lb, ub) = joint_velocity_bounds(&robot, &q, period);
        assert_eq!((qp.lb, qp.ub), (lb, ub));
        // A large one is clipped to the floor.
        let big = BetaTerm {
            hess: hess * 1e4,
            ..term
        };
        let conv = build_qp(&settings, &robot, &q, &rows, &big, &mut qp);
        assert!(conv.clipped);
        let floor = settings.ik.eigenvalue_floor();
        let min = qp.p.symmetric_eigenvalues().min();
        assert!(min >= floor * (1.0 - 1e-9), "{min} < {floor}");
    }

    #[test]
    fn joint_bounds_respect_position_and_velocity_limits() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let mut q = Q7::zeros();
        q[1] = robot.upper()[1] - 1e-4;
        q[2] = robot.upper()[2] + 0.01; // outside: may only come back
        let (lb, ub) = joint_velocity_bounds(&robot, &q, 1e-3);
        assert!((ub[1] - 0.1).abs() < 1e-9 && lb[1] == -robot.velocity_limits()[1]);
        assert!(ub[2] == 0.0 && lb[2] < 0.0);
        assert!(ub[0] == robot.velocity_limits()[0]);
    }
}
