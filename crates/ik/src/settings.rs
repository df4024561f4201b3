//! Back-end settings with the (ours) defaults the paper does not give.

use clap::ValueEnum;
use ivf_guidance::{GradientMethod, HessianMethod};
use serde::{Deserialize, Serialize};

/// How `mu` of eq. (13) scales the delta/h bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MuRule {
    /// The paper: one `mu` (gated by `xdot_delta < 0`) on both sides of the delta and h rows.
    #[default]
    Symmetric,
    /// Cone-safe: only the outward side (`delta` velocity < 0) and the `h` rows shrink near the
    /// boundary, by the position-only gain; the inward side keeps its full width.
    OneSided,
}

/// How the sign and size of the beta term follow beta.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BetaRule {
    /// The paper: maximise `s beta` with `s = +1` below 90 deg, `-1` above (chatters at 90).
    #[default]
    BangBang,
    /// Maximise `-cos^2(beta)`: gradient `sin(2 beta) grad beta`, zero at 90 deg.
    Smooth,
}

/// Whether the Hessian of beta enters the QP cost `Q~` (eq. 14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Hessian {
    /// `Q~ = Q` (first-order beta term).
    #[default]
    Off,
    /// `Q~ = Q - k T H_beta`, convexified when not positive definite.
    On,
}

impl Hessian {
    /// Whether it is on.
    pub fn is_on(self) -> bool {
        self == Hessian::On
    }
}

ivf_guidance::option_names!(MuRule, BetaRule, Hessian);

/// Settings shared by every back-end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkSettings {
    /// Control period `T` (s). (ours: 1 ms)
    pub period: f64,
    /// Gain `|k|` of the beta term: classical `zeta = k grad`, and the QP's eq. (14) coefficient
    /// is `k / T` so that both move beta equally fast when unconstrained. (ours: 0.2)
    pub k: f64,
    /// Diagonal of `Q` (joint-velocity weight). (ours: identity)
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub q_weight: [f64; 7],
    /// `xdot_dmax`: largest delta/h velocity for beta adjustment (m/s), eq. (12). (ours: 0.05)
    pub xdot_dmax: f64,
    /// Boundary-layer width `eps` of `mu`, eq. (13) (m). (ours: 0.01, as `eps_r`)
    pub mu_eps: f64,
    /// `mu` rule.
    pub mu_rule: MuRule,
    /// Beta sign rule.
    pub beta_rule: BetaRule,
    /// Gradient of beta.
    pub gradient: GradientMethod,
    /// `H_beta` in `Q~` (eq. 14).
    pub hessian: Hessian,
    /// How `H_beta` is computed when it is on.
    pub hessian_method: HessianMethod,
    /// Joint position and velocity limits as bounds on `qdot` (the paper has none).
    pub joint_limits: bool,
    /// Contact gate: force (N) from which the operator counts as touching the handle. (ours: 0.3,
    /// the paper's "even 0.3 N")
    pub contact_force: f64,
    /// Contact gate: torque (N m) from which the operator counts as touching. (ours: 0.03)
    pub contact_torque: f64,
    /// Smallest eigenvalue allowed in `Q~`, as a fraction of the smallest `Q` weight; below it
    /// eigenvalues are clipped. (ours: 0.1. A tiny floor leaves a direction with almost no cost,
    /// and where it reaches the elbow self-motion, which no constraint bounds, `qdot` runs away
    /// and the QP is ill-conditioned for every solver.)
    pub convexify_floor: f64,
    /// Damped pseudo-inverse: manipulability below which damping starts. (ours: 0.02)
    pub manipulability_threshold: f64,
    /// Damped pseudo-inverse: largest damping `lambda_0` (same unit as the Jacobian's entries).
    /// (ours: 0.05)
    pub pinv_lambda_max: f64,
    /// Hand-guiding limit of the TCP's translational speed (m/s), applied by the controller after
    /// the back-end by scaling `qdot` uniformly; `inf` turns it off. (ours: 0.25, the reduced speed
    /// ISO 10218-1 names for hand guiding)
    pub tcp_speed_limit: f64,
    /// Hand-guiding limit of the TCP's angular speed (rad/s); `inf` turns it off. (ours: 1.0)
    pub tcp_angular_speed_limit: f64,
    /// Compute deadline of one control step (us): a slower step is reported. (ours: 1000, the
    /// 1 kHz period)
    pub step_deadline_us: f64,
    /// Radius (m) inside which the beta term fades linearly to zero toward the target: there the
    /// direction to the target, and with it beta, means nothing, and the term's `1/dist` gradient
    /// would move the TCP around the target. 0 turns the fade off. (ours: 0.01)
    pub beta_fade_radius: f64,
    /// Hold the robot (zero `qdot`) while the wrench is below the contact gate: with nobody on
    /// the handle, sensor noise must not move the arm. (ours: on)
    pub hold_without_contact: bool,
    /// Time the back-end's solve on its own (`StepDiagnostics::solve_time`; two clock reads,
    /// about 45 ns here). Off, `solve_time` is zero: the control loop does not read it, and the
    /// controller times the whole step either way (`SafetyReport::compute_us`). Clarabel and
    /// OSQP report their own timers regardless. (ours: off; `ivf step` turns it on)
    pub time_solve: bool,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            period: 1e-3,
            k: 0.2,
            q_weight: [1.0; 7],
            xdot_dmax: 0.05,
            mu_eps: 0.01,
            mu_rule: MuRule::Symmetric,
            beta_rule: BetaRule::BangBang,
            gradient: GradientMethod::Analytic,
            hessian: Hessian::Off,
            hessian_method: HessianMethod::Analytic,
            joint_limits: false,
            contact_force: 0.3,
            contact_torque: 0.03,
            convexify_floor: 0.1,
            manipulability_threshold: 0.02,
            pinv_lambda_max: 0.05,
            tcp_speed_limit: 0.25,
            tcp_angular_speed_limit: 1.0,
            step_deadline_us: 1000.0,
            beta_fade_radius: 0.01,
            hold_without_contact: true,
            time_solve: false,
        }
    }
}

/// A rejected setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("IK setting {field} = {value}: expected {expected}")]
pub struct SettingsError {
    /// Field name.
    pub field: &'static str,
    /// The value.
    pub value: String,
    /// What is accepted.
    pub expected: &'static str,
}

impl IkSettings {
    /// The eigenvalue floor of `Q~` itself: [`Self::convexify_floor`] times the smallest `Q`
    /// weight.
    pub fn eigenvalue_floor(&self) -> f64 {
        self.convexify_floor * self.q_weight.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let check = |field, v: f64, ok: bool, expected| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(SettingsError {
                    field,
                    value: ivf_kinematics::show(v),
                    expected,
                })
            }
        };
        check(
            "period",
            self.period,
            (1e-5..=0.1).contains(&self.period),
            "a period from 1e-5 to 0.1 s (10 Hz to 100 kHz)",
        )?;
        check("k", self.k, self.k >= 0.0, "a gain >= 0")?;
        for w in self.q_weight {
            check("q_weight", w, w > 0.0, "weights > 0")?;
        }
        check(
            "xdot_dmax",
            self.xdot_dmax,
            self.xdot_dmax >= 0.0,
            "a speed >= 0 (m/s)",
        )?;
        check("mu_eps", self.mu_eps, self.mu_eps > 0.0, "a length > 0 (m)")?;
        check(
            "beta_fade_radius",
            self.beta_fade_radius,
            (0.0..=1.0).contains(&self.beta_fade_radius),
            "a length in [0, 1] m (0: no fade)",
        )?;
        check(
            "contact_force",
            self.contact_force,
            self.contact_force >= 0.0,
            "a force >= 0 (N)",
        )?;
        check(
            "contact_torque",
            self.contact_torque,
            self.contact_torque >= 0.0,
            "a torque >= 0 (N m)",
        )?;
        check(
            "convexify_floor",
            self.convexify_floor,
            self.convexify_floor > 0.0,
            "a value > 0",
        )?;
        check(
            "manipulability_threshold",
            self.manipulability_threshold,
            self.manipulability_threshold >= 0.0,
            "a value >= 0",
        )?;
        // Limits may be infinite (off), never zero, negative or NaN.
        for (field, v, expected) in [
            (
                "tcp_speed_limit",
                self.tcp_speed_limit,
                "a speed > 0 (m/s; inf: off)",
            ),
            (
                "tcp_angular_speed_limit",
                self.tcp_angular_speed_limit,
                "a speed > 0 (rad/s; inf: off)",
            ),
            (
                "step_deadline_us",
                self.step_deadline_us,
                "a time > 0 (us; inf: off)",
            ),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(SettingsError {
                    field,
                    value: ivf_kinematics::show(v),
                    expected,
                });
            }
        }
        check(
            "pinv_lambda_max",
            self.pinv_lambda_max,
            self.pinv_lambda_max >= 0.0,
            "a value >= 0",
        )?;
        Ok(())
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
            let s = IkSettings {
                period,
                ..Default::default()
            };
            match s.validate() {
                Ok(()) => assert!(ok, "period {period} accepted"),
                Err(e) => {
                    assert!(!ok, "period {period}: {e}");
                    assert_eq!(e.field, "period");
                }
            }
        }
        let e = IkSettings {
            q_weight: [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!((e.field, e.value.as_str()), ("q_weight", "0"));
    }

    #[test]
    fn option_names_agree_on_the_command_line_and_in_files() {
        ivf_guidance::options::serde_names_match::<MuRule>().unwrap();
        ivf_guidance::options::serde_names_match::<BetaRule>().unwrap();
        ivf_guidance::options::serde_names_match::<Hessian>().unwrap();
        let s: IkSettings = toml::from_str("hessian = \"on\"\nmu_rule = \"one-sided\"").unwrap();
        assert_eq!((s.hessian, s.mu_rule), (Hessian::On, MuRule::OneSided));
    }
}
