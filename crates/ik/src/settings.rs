//! Back-end settings with the (ours) defaults the paper does not give.

use ivf_guidance::{GradientMethod, HessianMethod};
use serde::{Deserialize, Serialize};

ivf_guidance::option_enum! {
    /// How `mu` of eq. (13) scales the delta/h bounds.
    #[derive(Default)]
    pub enum MuRule {
        /// The paper: one `mu` (gated by `xdot_delta < 0`) on both sides of the delta and h rows.
        #[default]
        Symmetric,
        /// Cone-safe: only the outward side (`delta` velocity < 0) and the `h` rows shrink near the
        /// boundary, by the position-only gain; the inward side keeps its full width.
        OneSided,
    }
}

ivf_guidance::option_enum! {
    /// How the sign and size of the beta term follow beta.
    #[derive(Default)]
    pub enum BetaRule {
        /// The paper: maximise `s beta` with `s = +1` below 90 deg, `-1` above (chatters at 90).
        #[default]
        BangBang,
        /// Maximise `-cos^2(beta)`: gradient `sin(2 beta) grad beta`, zero at 90 deg.
        Smooth,
    }
}

ivf_guidance::option_enum! {
    /// Whether the Hessian of beta enters the QP cost `Q~` (eq. 14), and how it is computed.
    #[derive(Default)]
    pub enum Hessian {
        /// `Q~ = Q` (first-order beta term).
        #[default]
        Off,
        /// `Q~ = Q - k T H_beta` with `H_beta` in closed form, convexified when not positive definite.
        Analytic,
        /// The same with `H_beta` by central differences of the analytic gradient.
        Numeric,
    }
}

impl Hessian {
    /// Whether it is on.
    pub fn is_on(self) -> bool {
        self != Hessian::Off
    }

    /// How `H_beta` is computed, when it is on.
    pub fn method(self) -> Option<HessianMethod> {
        match self {
            Hessian::Off => None,
            Hessian::Analytic => Some(HessianMethod::Analytic),
            Hessian::Numeric => Some(HessianMethod::Numeric),
        }
    }
}

/// The control loop's timing. (`[loop]` in files)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopSettings {
    /// Control period `T` (s); the simulator's time step too. (ours: 1 ms)
    pub period: f64,
}

impl Default for LoopSettings {
    fn default() -> Self {
        Self { period: 1e-3 }
    }
}

/// The beta term of eq. (9)-(14): its gain, sign rule, gradient, fade, and the delta/h rows
/// through which the QP adjusts beta. (`[beta]` in files)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BetaTermSettings {
    /// Gain `|k|`: classical `zeta = k grad`, and the QP's eq. (14) coefficient is `k / T` so
    /// that both move beta equally fast when unconstrained. (ours: 0.2)
    pub k: f64,
    /// Sign rule.
    pub rule: BetaRule,
    /// Gradient of beta.
    pub gradient: GradientMethod,
    /// Radius (m) inside which the term fades linearly to zero toward the target: there the
    /// direction to the target, and with it beta, means nothing, and the term's `1/dist` gradient
    /// would move the TCP around the target. 0 turns the fade off. (ours: 0.01)
    pub fade_radius: f64,
    /// `xdot_dmax`: largest delta/h velocity for beta adjustment (m/s), eq. (12). (ours: 0.05)
    pub xdot_dmax: f64,
    /// Boundary-layer width `eps` of `mu`, eq. (13) (m). (ours: 0.01, as `eps_r`)
    pub mu_eps: f64,
    /// `mu` rule.
    pub mu_rule: MuRule,
}

impl Default for BetaTermSettings {
    fn default() -> Self {
        Self {
            k: 0.2,
            rule: BetaRule::BangBang,
            gradient: GradientMethod::Analytic,
            fade_radius: 0.01,
            xdot_dmax: 0.05,
            mu_eps: 0.01,
            mu_rule: MuRule::Symmetric,
        }
    }
}

/// The back-end's formulation: the QP's cost and bounds, the classical projector's damping.
/// (`[ik]` in files)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkSettings {
    /// Diagonal of `Q` (joint-velocity weight). (ours: identity)
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub q_weight: [f64; 7],
    /// `H_beta` in `Q~` (eq. 14), and how it is computed.
    pub hessian: Hessian,
    /// Joint position and velocity limits as bounds on `qdot` (the paper has none).
    pub joint_limits: bool,
    /// Smallest eigenvalue allowed in `Q~`, as a fraction of the smallest `Q` weight; below it
    /// eigenvalues are clipped. (ours: 0.1. A tiny floor leaves a direction with almost no cost,
    /// and where it reaches the elbow self-motion, which no constraint bounds, `qdot` runs away
    /// and the QP is ill-conditioned for every solver.)
    pub convexify_floor: f64,
    /// Classical damped pseudo-inverse: manipulability below which damping starts. (ours: 0.02)
    pub manipulability_threshold: f64,
    /// Classical damped pseudo-inverse: largest damping `lambda_0` (same unit as the Jacobian's
    /// entries). (ours: 0.05)
    pub pinv_lambda_max: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            q_weight: [1.0; 7],
            hessian: Hessian::Off,
            joint_limits: false,
            convexify_floor: 0.1,
            manipulability_threshold: 0.02,
            pinv_lambda_max: 0.05,
        }
    }
}

/// Everything a back-end reads: the loop period, its formulation and the beta term.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BackendSettings {
    /// The loop's timing.
    pub control_loop: LoopSettings,
    /// The formulation.
    pub ik: IkSettings,
    /// The beta term.
    pub beta: BetaTermSettings,
}

/// Largest beta gain `k` accepted (ours: fifty times the default; the term's TCP speed stays
/// bounded by `xdot_dmax` and the TCP speed limit whatever `k` is).
pub const MAX_BETA_GAIN: f64 = 10.0;

/// A rejected setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting {field} = {value}: expected {expected}")]
pub struct SettingsError {
    /// Field name, with its table (`ik.q_weight`, `beta.k`, ...).
    pub field: &'static str,
    /// The value.
    pub value: String,
    /// What is accepted.
    pub expected: &'static str,
}

/// `Ok` when `v` is finite and `ok`, else the error naming `field`.
pub fn check(
    field: &'static str,
    v: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), SettingsError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(SettingsError {
            field,
            value: ivf_kinematics::show(v),
            expected,
        })
    }
}

impl LoopSettings {
    /// Check the period.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "loop.period",
            self.period,
            (1e-5..=0.1).contains(&self.period),
            "a period from 1e-5 to 0.1 s (10 Hz to 100 kHz)",
        )
    }
}

impl BetaTermSettings {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "beta.k",
            self.k,
            (0.0..=MAX_BETA_GAIN).contains(&self.k),
            "a gain in [0, 10]",
        )?;
        // Its upper bound, the TCP speed limit, is checked with the safety table.
        check(
            "beta.xdot_dmax",
            self.xdot_dmax,
            self.xdot_dmax >= 0.0,
            "a speed >= 0 (m/s), at most safety.tcp_speed_limit",
        )?;
        check(
            "beta.mu_eps",
            self.mu_eps,
            self.mu_eps >= 1e-6 && self.mu_eps <= 1.0,
            "a length in [1e-6, 1] m",
        )?;
        check(
            "beta.fade_radius",
            self.fade_radius,
            (0.0..=1.0).contains(&self.fade_radius),
            "a length in [0, 1] m (0: no fade)",
        )
    }
}

impl IkSettings {
    /// The eigenvalue floor of `Q~` itself: [`Self::convexify_floor`] times the smallest `Q`
    /// weight.
    pub fn eigenvalue_floor(&self) -> f64 {
        self.convexify_floor * self.q_weight.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for w in self.q_weight {
            check(
                "ik.q_weight",
                w,
                (1e-6..=1e6).contains(&w),
                "weights in [1e-6, 1e6]",
            )?;
        }
        check(
            "ik.convexify_floor",
            self.convexify_floor,
            (1e-9..=1.0).contains(&self.convexify_floor),
            "a fraction of the smallest weight in [1e-9, 1]",
        )?;
        check(
            "ik.manipulability_threshold",
            self.manipulability_threshold,
            (0.0..=1.0).contains(&self.manipulability_threshold),
            "a manipulability in [0, 1]",
        )?;
        check(
            "ik.pinv_lambda_max",
            self.pinv_lambda_max,
            (0.0..=1.0).contains(&self.pinv_lambda_max),
            "a damping in [0, 1]",
        )
    }
}

impl BackendSettings {
    /// Check every part.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.control_loop.validate()?;
        self.ik.validate()?;
        self.beta.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_settings_name_the_field() {
        for (period, ok) in [
            (1e-3, true),
            (1e-300, false),
            (5.0, false),
            (f64::NAN, false),
        ] {
            match (LoopSettings { period }).validate() {
                Ok(()) => assert!(ok, "period {period} accepted"),
                Err(e) => {
                    assert!(!ok, "period {period}: {e}");
                    assert_eq!(e.field, "loop.period");
                }
            }
        }
        let e = IkSettings {
            q_weight: [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!((e.field, e.value.as_str()), ("ik.q_weight", "0"));
        let e = BackendSettings {
            beta: BetaTermSettings {
                fade_radius: -1.0,
                ..Default::default()
            },
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "beta.fade_radius");
        assert!(e.to_string().contains("beta.fade_radius = -1"), "{e}");
    }

    #[test]
    fn option_names_agree_on_the_command_line_and_in_files() {
        ivf_guidance::options::assert_serde_names::<MuRule>();
        ivf_guidance::options::assert_serde_names::<BetaRule>();
        ivf_guidance::options::assert_serde_names::<Hessian>();
        let s: IkSettings = toml::from_str("hessian = \"numeric\"").unwrap();
        assert_eq!(s.hessian.method(), Some(HessianMethod::Numeric));
        let b: BetaTermSettings = toml::from_str("mu_rule = \"one-sided\"").unwrap();
        assert_eq!(b.mu_rule, MuRule::OneSided);
    }
}
