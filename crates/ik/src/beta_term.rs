//! The beta term of eq. (9)-(14): whether it acts, its sign, gradient and Hessian.

use crate::settings::{BackendSettings, BetaRule, BetaTermSettings};
use crate::StepInput;
use ivf_guidance::{beta, BetaUndefined};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use nalgebra::SMatrix;

/// Why the beta term is or is not acting at a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BetaTermState {
    /// It acts.
    Active,
    /// The scheme has no beta term (e.g. `vf`) or `k = 0`.
    Disabled,
    /// Contact gate: the operator does not touch the handle.
    NoContact,
    /// beta or its gradient is undefined here.
    Undefined(BetaUndefined),
}

impl BetaTermState {
    /// Short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            BetaTermState::Active => "active",
            BetaTermState::Disabled => "disabled",
            BetaTermState::NoContact => "no_contact",
            BetaTermState::Undefined(_) => "undefined",
        }
    }
}

/// The objective `k phi(q)` that the beta term maximises, linearised: `grad = k grad phi`,
/// `hess = k H phi` (zero unless the Hessian is on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaTerm {
    /// State.
    pub state: BetaTermState,
    /// beta at the step (rad), where defined.
    pub beta: Option<f64>,
    /// `k grad phi`: classical `zeta`, and `-F` of the QP.
    pub grad: Q7,
    /// `k H phi` (zero when the Hessian is off or the term is inactive).
    pub hess: SMatrix<f64, 7, 7>,
    /// The term's weight in [0, 1]: 0 when inactive, [`fade_factor`] when active. It also scales
    /// the width of the QP's delta/h intervals, which exist for the term only.
    pub weight: f64,
}

impl BetaTerm {
    pub(crate) fn inactive(state: BetaTermState, beta: Option<f64>) -> Self {
        Self {
            state,
            beta,
            grad: Q7::zeros(),
            hess: SMatrix::zeros(),
            weight: 0.0,
        }
    }
}

/// The beta term's weight at distance `dist` (m) from the target: it fades linearly to zero inside
/// `fade_radius`, where the direction to the target, and so beta, loses its meaning and the
/// term's `1/dist` gradient would move the TCP around the target. (ours)
pub fn fade_factor(settings: &BetaTermSettings, dist: f64) -> f64 {
    let r = settings.fade_radius;
    if r > 0.0 {
        (dist / r).min(1.0)
    } else {
        1.0
    }
}

/// Evaluate the beta term at the input's pose (its log is the guidance's); `scratch` is
/// overwritten.
#[inline(always)]
pub fn evaluate(
    settings: &BackendSettings,
    robot: &Robot7,
    input: &StepInput<'_>,
    scratch: &mut KinematicsData<7>,
) -> BetaTerm {
    let pose = input.pose;
    let (bs, hessian) = (&settings.beta, settings.ik.hessian);
    // beta for the diagnostics; when the term acts, the gradient brings it.
    let beta_now = || beta::beta_at(pose).ok().map(|b| b.beta);
    if !input.beta_enabled || bs.k == 0.0 {
        return BetaTerm::inactive(BetaTermState::Disabled, beta_now());
    }
    if !input.in_contact {
        return BetaTerm::inactive(BetaTermState::NoContact, beta_now());
    }
    let (g, hb) = if let Some(method) = hessian.method() {
        match beta::gradient_and_hessian(bs.gradient, method, robot, pose, scratch) {
            Ok((g, h)) => (g, Some(h)),
            Err(e) => return BetaTerm::inactive(BetaTermState::Undefined(e), beta_now()),
        }
    } else {
        match beta::gradient(bs.gradient, robot, pose, scratch) {
            Ok(g) => (g, None),
            Err(e) => return BetaTerm::inactive(BetaTermState::Undefined(e), beta_now()),
        }
    };
    let b = g.beta;
    let k = bs.k;
    let (grad, hess) = match bs.rule {
        BetaRule::BangBang => {
            let s = if b < std::f64::consts::FRAC_PI_2 {
                k
            } else {
                -k
            };
            (g.grad * s, hb.map_or(SMatrix::zeros(), |h| h * s))
        }
        BetaRule::Smooth => {
            // phi = -cos^2 beta: grad = sin(2b) grad b, H = sin(2b) H_b + 2 cos(2b) grad grad'.
            let (s2, c2) = (2.0 * b).sin_cos();
            let h = hb.map_or(SMatrix::zeros(), |h| {
                (h * s2 + g.grad * g.grad.transpose() * (2.0 * c2)) * k
            });
            (g.grad * (k * s2), h)
        }
    };
    let fade = fade_factor(bs, (pose.target().position - pose.tcp().translation).norm());
    // With the Hessian off `hess` is zero: no 49 products (the same bits, `fade` is in [0, 1]).
    let grad = grad * fade;
    let hess = if hessian.is_on() { hess * fade } else { hess };
    BetaTerm {
        weight: fade,
        state: BetaTermState::Active,
        beta: Some(b),
        grad,
        hess,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::Hessian;
    use ivf_guidance::{beta::PoseToTarget, Guidance, GuidanceParams, GuidanceState, Target};
    use ivf_kinematics::{kuka_lbr_med7_r800, so3};
    use nalgebra::Vector3;
    use std::f64::consts::FRAC_PI_2;

    type M7 = SMatrix<f64, 7, 7>;

    const Q: [f64; 7] = [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1];

    /// A target `dist` from the TCP at `q` along `dir`, turned by `rotvec` from the TCP's
    /// orientation at `q0` (so that moving `q` does not move the target).
    fn target_from(q0: &Q7, dir: Vector3<f64>, dist: f64, rotvec: Vector3<f64>) -> Target {
        let robot = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(q0, &mut kin);
        Target {
            position: kin.tcp.translation + dir.normalize() * dist,
            rotation: so3::exp(&rotvec) * kin.tcp.rotation,
        }
    }

    /// The beta term at `q` toward `target`, in contact with a push along +x.
    fn term_at(s: &BackendSettings, q: &Q7, target: &Target) -> BetaTerm {
        let (f, tau) = (Vector3::new(1.0, 0.0, 0.0), Vector3::zeros());
        crate::test_state::with_step_input(q, *target, f, tau, |robot, kin, input| {
            evaluate(s, robot, input, &mut kin.clone())
        })
    }

    /// beta, its gradient and Hessian at `q` by the guidance crate (the reference).
    fn beta_at(q: &Q7, target: &Target) -> (f64, Q7, SMatrix<f64, 7, 7>) {
        let robot = kuka_lbr_med7_r800();
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(q, &mut kin);
        let mut scratch = kin.clone();
        let pose = PoseToTarget::new(q, &kin, target);
        let (g, h) = beta::gradient_and_hessian(
            beta::GradientMethod::Analytic,
            beta::HessianMethod::Analytic,
            &robot,
            &pose,
            &mut scratch,
        )
        .unwrap();
        (g.beta, g.grad, h)
    }

    fn settings(rule: BetaRule, hessian: Hessian, k: f64) -> BackendSettings {
        let mut s = BackendSettings::default();
        s.beta.rule = rule;
        s.beta.k = k;
        s.beta.fade_radius = 0.0;
        s.ik.hessian = hessian;
        s
    }

    /// Targets on both sides of beta = 90 deg: the rotation's axis turned from along the push
    /// direction (beta near 0) to against it (near 180).
    fn both_sides() -> Vec<Target> {
        let q = Q7::from_column_slice(&Q);
        let dir = Vector3::new(1.0, 0.5, -0.3);
        let targets: Vec<Target> = [0.0, 0.6, 1.2, 1.9, 2.5, 3.0]
            .iter()
            .map(|&a: &f64| {
                let axis = Vector3::new(a.cos(), a.sin(), 0.3).normalize();
                target_from(&q, dir, 0.3, axis * 0.8)
            })
            .collect();
        let betas: Vec<f64> = targets.iter().map(|t| beta_at(&q, t).0).collect();
        assert!(betas.iter().any(|&b| b < FRAC_PI_2 - 0.2), "{betas:?}");
        assert!(betas.iter().any(|&b| b > FRAC_PI_2 + 0.2), "{betas:?}");
        targets
    }

    #[test]
    fn bang_bang_pushes_beta_toward_90_with_gain_k() {
        // eq. (11): zeta = +k grad beta below 90 deg, -k grad beta above.
        let q = Q7::from_column_slice(&Q);
        for hessian in [Hessian::Off, Hessian::Analytic] {
            let s = settings(BetaRule::BangBang, hessian, 0.3);
            for t in both_sides() {
                let (b, gb, hb) = beta_at(&q, &t);
                let term = term_at(&s, &q, &t);
                assert_eq!(term.state, BetaTermState::Active);
                assert_eq!(term.beta, Some(b));
                assert_eq!(term.weight, 1.0);
                let sign = if b < FRAC_PI_2 { 1.0 } else { -1.0 };
                assert!((term.grad - gb * (0.3 * sign)).amax() <= 1e-12 * gb.amax());
                // Moving along the term's gradient moves beta toward 90 deg.
                assert!(term.grad.dot(&gb) * (FRAC_PI_2 - b) > 0.0);
                let want = if hessian.is_on() {
                    hb * (0.3 * sign)
                } else {
                    M7::zeros()
                };
                assert!((term.hess - want).amax() <= 1e-12 * hb.amax());
            }
        }
    }

    #[test]
    fn smooth_rule_is_the_gradient_and_hessian_of_k_times_minus_cos_squared_beta() {
        // phi = -cos^2 beta, checked against central differences of k phi along the path
        // q + h d (gradient) and of the term's own gradient (Hessian).
        let q = Q7::from_column_slice(&Q);
        let d = Q7::from_column_slice(&[0.3, -0.5, 0.2, 0.7, -0.4, 0.1, 0.6]).normalize();
        let h = 1e-5;
        let k = 0.3;
        let phi = |q: &Q7, t: &Target| -k * beta_at(q, t).0.cos().powi(2);
        let s = settings(BetaRule::Smooth, Hessian::Analytic, k);
        for t in both_sides() {
            let (b, gb, _) = beta_at(&q, &t);
            let term = term_at(&s, &q, &t);
            assert!(term.grad.dot(&gb) * (FRAC_PI_2 - b) > 0.0);
            let (qp, qm) = (q + d * h, q - d * h);
            let slope = (phi(&qp, &t) - phi(&qm, &t)) / (2.0 * h);
            assert!((term.grad.dot(&d) - slope).abs() < 1e-6 * (1.0 + slope.abs()));
            let curve = (term_at(&s, &qp, &t).grad - term_at(&s, &qm, &t).grad) / (2.0 * h);
            let err = (term.hess * d - curve).amax();
            assert!(err < 1e-5 * (1.0 + curve.amax()), "{err}");
            let off = term_at(&settings(BetaRule::Smooth, Hessian::Off, k), &q, &t);
            assert_eq!(off.grad, term.grad);
            assert_eq!(off.hess, M7::zeros());
        }
    }

    #[test]
    fn the_term_is_off_without_gain_contact_or_enable() {
        let robot = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&Q);
        let t = target_from(
            &q,
            Vector3::new(1.0, 0.0, 0.0),
            0.3,
            Vector3::new(0.0, 0.5, 0.2),
        );
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(&q, &mut kin);
        let mut scratch = kin.clone();
        let g = Guidance::new(GuidanceParams::default(), &kin.tcp.translation, t).unwrap();
        let pose = PoseToTarget::new(&q, &kin, &g.fixture.target);
        let (f, tau) = (Vector3::new(1.0, 0.0, 0.0), Vector3::zeros());
        let out = g.evaluate_at(&mut GuidanceState::default(), &pose, &f, &tau);
        let b = beta_at(&q, &t).0;
        let run =
            |k: f64, in_contact: bool, beta_enabled: bool, scratch: &mut KinematicsData<7>| {
                let s = settings(BetaRule::BangBang, Hessian::Off, k);
                let input = StepInput {
                    pose: &pose,
                    guidance: &out,
                    in_contact,
                    beta_enabled,
                };
                evaluate(&s, &robot, &input, scratch)
            };
        for (k, contact, enabled, state) in [
            (0.0, true, true, BetaTermState::Disabled),
            (0.2, true, false, BetaTermState::Disabled),
            (0.2, false, true, BetaTermState::NoContact),
            (0.2, false, false, BetaTermState::Disabled),
        ] {
            let term = run(k, contact, enabled, &mut scratch);
            assert_eq!(
                term.state, state,
                "k {k} contact {contact} enabled {enabled}"
            );
            assert_eq!(term.beta, Some(b));
            assert_eq!(
                (term.weight, term.grad, term.hess),
                (0.0, Q7::zeros(), M7::zeros())
            );
        }
        assert_eq!(
            run(0.2, true, true, &mut scratch).state,
            BetaTermState::Active
        );
        let names: Vec<&str> = [
            BetaTermState::Active,
            BetaTermState::Disabled,
            BetaTermState::NoContact,
            BetaTermState::Undefined(BetaUndefined::AtTargetPosition { dist: 0.0 }),
        ]
        .iter()
        .map(|s| s.name())
        .collect();
        assert_eq!(names, ["active", "disabled", "no_contact", "undefined"]);
    }

    #[test]
    fn the_term_fades_inside_its_radius() {
        let q = Q7::from_column_slice(&Q);
        let at = |dist: f64, radius: f64| {
            let mut s = settings(BetaRule::BangBang, Hessian::Analytic, 0.2);
            s.beta.fade_radius = radius;
            let t = target_from(
                &q,
                Vector3::new(1.0, 1.0, 0.0),
                dist,
                Vector3::new(0.2, 0.1, 0.4),
            );
            term_at(&s, &q, &t)
        };
        let r = 0.01;
        let (inside, unfaded) = (at(r / 4.0, r), at(r / 4.0, 0.0));
        assert_eq!(inside.state, BetaTermState::Active);
        assert!((inside.weight - 0.25).abs() < 1e-12 && unfaded.weight == 1.0);
        assert!((inside.grad - unfaded.grad * 0.25).amax() < 1e-12 * unfaded.grad.amax());
        assert!((inside.hess - unfaded.hess * 0.25).amax() < 1e-12 * unfaded.hess.amax());
        let (outside, unfaded) = (at(2.0 * r, r), at(2.0 * r, 0.0));
        assert_eq!(outside.grad, unfaded.grad);
        assert_eq!(outside.hess, unfaded.hess);
        let s = BetaTermSettings::default();
        assert_eq!(fade_factor(&s, 0.0), 0.0);
        assert!((fade_factor(&s, 0.3 * s.fade_radius) - 0.3).abs() < 1e-15);
        assert_eq!(fade_factor(&s, 5.0 * s.fade_radius), 1.0);
    }
}
