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
    use ivf_guidance::{beta::PoseToTarget, Guidance, GuidanceParams, GuidanceState, Target};
    use ivf_kinematics::kuka_lbr_med7_r800;
    use nalgebra::Vector3;

    #[test]
    fn the_term_fades_inside_its_radius() {
        let robot = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(&q, &mut kin);
        let mut scratch = kin.clone();
        let mut at = |dist: f64, radius: f64| {
            let s = BackendSettings {
                beta: BetaTermSettings {
                    fade_radius: radius,
                    ..Default::default()
                },
                ..Default::default()
            };
            let target = Target {
                position: kin.tcp.translation + Vector3::new(1.0, 1.0, 0.0).normalize() * dist,
                rotation: ivf_kinematics::so3::exp(&Vector3::new(0.2, 0.1, 0.4)) * kin.tcp.rotation,
            };
            let g = Guidance::new(GuidanceParams::default(), &kin.tcp.translation, target).unwrap();
            let (f, tau) = (Vector3::new(1.0, 0.0, 0.0), Vector3::zeros());
            let pose = PoseToTarget::new(&q, &kin, &g.fixture.target);
            let out = g.evaluate_at(&mut GuidanceState::default(), &pose, &f, &tau);
            let input = StepInput {
                pose: &pose,
                guidance: &out,
                in_contact: true,
                beta_enabled: true,
            };
            evaluate(&s, &robot, &input, &mut scratch)
        };
        let r = 0.01;
        let (inside, unfaded) = (at(r / 4.0, r), at(r / 4.0, 0.0));
        assert_eq!(inside.state, BetaTermState::Active);
        assert!((inside.weight - 0.25).abs() < 1e-12 && unfaded.weight == 1.0);
        assert!((inside.grad - unfaded.grad * 0.25).amax() < 1e-12 * unfaded.grad.amax());
        let (outside, unfaded) = (at(2.0 * r, r), at(2.0 * r, 0.0));
        assert_eq!(outside.grad, unfaded.grad);
        assert_eq!(fade_factor(&BetaTermSettings::default(), 0.0), 0.0);
    }
}
