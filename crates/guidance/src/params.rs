//! The guidance parameter set, with the paper's values or documented (ours) defaults.

use serde::{Deserialize, Serialize};
use std::path::Path;

crate::option_enum! {
    /// How the preferred-direction coefficient `c_p` of eq. (2) is computed.
    #[derive(Default)]
    pub enum CpRule {
        /// The paper's literal rule: like `c_a` with the force condition dropped, so motion toward the
        /// target slows in the boundary layer and stops outside the cone.
        #[default]
        Paper,
        /// `c_p = 1`: motion along `eta_g` runs along a generator line to the apex and cannot leave
        /// the cone, so it is never gated.
        Ungated,
    }
}

crate::option_enum! {
    /// What S-VF's rotation mode does with the translation (Sec. IV).
    #[derive(Default)]
    pub enum SvfRotate {
        /// The translational fixture keeps acting: forces that come with twisting move the TCP, the
        /// drift the paper gives as the cause of S-VF's position error. (ours: the paper does not say
        /// how the mode is switched)
        #[default]
        Fixture,
        /// The translation is held (`v = 0`) while rotating.
        Locked,
    }
}

/// Parameters of the guidance layer. Field docs say which come from the paper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidanceParams {
    /// Overall rotational compliance `c` (rad/(s N m)), eq. (4). Paper: 0.5.
    pub c: f64,
    /// Compliance ratio of the non-preferred rotation directions `c_tau`, eq. (4). Paper: 0.2.
    pub c_tau: f64,
    /// Cone half-angle `phi` (deg), eq. (1). (ours: 15; the paper gives no value and calls it the
    /// "opening angle".)
    pub cone_half_angle_deg: f64,
    /// Boundary-layer width `eps_r` (m) of `c_a`, `c_p`, eq. (3). (ours: 0.01)
    pub eps_r: f64,
    /// Damping along `eta_g` (N s/m), eq. (5). Paper: 100.
    pub d_min: f64,
    /// Damping across `eta_g` (N s/m), eq. (5). (ours: `sqrt(d_min d_max)` when absent.)
    pub d_mid: Option<f64>,
    /// Damping against `eta_g` (N s/m), eq. (5). Paper: 3000.
    pub d_max: f64,
    /// Rule for `c_p`.
    pub cp_rule: CpRule,
    /// S-VF's rotation mode: translation under its fixture, or held.
    pub svf_rotate: SvfRotate,
    /// Regularisation angle (rad) of the projector `[g]` at the target orientation:
    /// `[g] ~ g g^T / (g^T g + theta_reg^2)`, so the admittance is finite and continuous at
    /// `theta = 0`. (ours: 1e-3; at theta = 1 deg it changes `[g]` by 0.3 %.)
    pub theta_reg: f64,
    /// Radius (m) of the tube around the cone axis inside which `delta` keeps its previous
    /// direction instead of following `e/|e|`, which turns fast there. (ours: 1e-4)
    pub axis_hold_radius: f64,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        Self {
            c: 0.5,
            c_tau: 0.2,
            cone_half_angle_deg: 15.0,
            eps_r: 0.01,
            d_min: 100.0,
            d_mid: None,
            d_max: 3000.0,
            cp_rule: CpRule::Paper,
            svf_rotate: SvfRotate::Fixture,
            theta_reg: 1e-3,
            axis_hold_radius: 1e-4,
        }
    }
}

/// A rejected parameter value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A field has a value outside its range.
    #[error("parameter {field} = {value}: expected {expected}")]
    Invalid {
        /// Field name.
        field: String,
        /// The value, as written.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// The file could not be read or parsed.
    #[error("parameter file {path}: {reason}")]
    File {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

pub(crate) fn check(field: &str, value: f64, ok: bool, expected: &str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            field: field.into(),
            value: ivf_kinematics::show(value),
            expected: expected.into(),
        })
    }
}

impl GuidanceParams {
    /// `d_mid`, defaulted to `sqrt(d_min d_max)` (ours).
    pub fn d_mid(&self) -> f64 {
        self.d_mid
            .unwrap_or_else(|| (self.d_min * self.d_max).sqrt())
    }

    /// Cone half-angle (rad).
    pub fn cone_half_angle(&self) -> f64 {
        self.cone_half_angle_deg.to_radians()
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "c",
            self.c,
            self.c > 0.0 && self.c <= 100.0,
            "a compliance in (0, 100] rad/(s N m)",
        )?;
        check(
            "c_tau",
            self.c_tau,
            self.c_tau > 0.0 && self.c_tau <= 1.0,
            "0 < c_tau <= 1",
        )?;
        let a = self.cone_half_angle_deg;
        check(
            "cone_half_angle_deg",
            a,
            a > 0.0 && a < 90.0,
            "an angle in (0, 90) deg",
        )?;
        check(
            "eps_r",
            self.eps_r,
            self.eps_r > 0.0 && self.eps_r <= 1.0,
            "a length in (0, 1] m",
        )?;
        // Damping bounds keep v = f/d finite and meaningful: below 1 N s/m a 10 N push would
        // command 10 m/s.
        check(
            "d_min",
            self.d_min,
            (1.0..=1e6).contains(&self.d_min),
            "a damping from 1 to 1e6 N s/m",
        )?;
        check(
            "d_max",
            self.d_max,
            self.d_max >= self.d_min && self.d_max <= 1e7,
            "a damping from d_min to 1e7 N s/m",
        )?;
        let dm = self.d_mid();
        check("d_mid", dm, dm >= self.d_min, "d_min <= d_mid")?;
        check("d_max", self.d_max, self.d_max >= dm, "d_mid <= d_max")?;
        check(
            "theta_reg",
            self.theta_reg,
            self.theta_reg > 0.0 && self.theta_reg <= 1.0,
            "an angle in (0, 1] rad",
        )?;
        let h = self.axis_hold_radius;
        check(
            "axis_hold_radius",
            h,
            (0.0..=0.1).contains(&h),
            "a length in [0, 0.1] m",
        )?;
        Ok(())
    }

    /// Parse and validate TOML text; absent fields take their defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, ParamError> {
        let p: Self = toml::from_str(text).map_err(|e| ParamError::File {
            path: "<text>".into(),
            reason: e.to_string(),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Read, parse and validate a parameter file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ParamError> {
        let file_err = |reason: String| ParamError::File {
            path: path.display().to_string(),
            reason,
        };
        let text =
            ivf_kinematics::input_file::read_text(path).map_err(|e| file_err(e.to_string()))?;
        let p: Self = toml::from_str(&text)
            .map_err(|e| file_err(ivf_kinematics::input_file::toml_error(&e, &text)))?;
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_the_papers() {
        let p = GuidanceParams::default();
        p.validate().unwrap();
        assert_eq!((p.c, p.c_tau, p.d_min, p.d_max), (0.5, 0.2, 100.0, 3000.0));
        assert!((p.d_mid() - 547.722).abs() < 1e-3);
    }

    #[test]
    fn bad_values_name_the_field() {
        let e = GuidanceParams::from_toml_str("d_min = -1.0").unwrap_err();
        assert!(e.to_string().contains("d_min = -1"), "{e}");
        let e = GuidanceParams::from_toml_str("d_mid = 5000.0").unwrap_err();
        assert!(e.to_string().contains("d_max"), "{e}");
        // d_min above d_max is reported as d_min's fault, not as the derived d_mid.
        let e = GuidanceParams::from_toml_str("d_min = 5000.0").unwrap_err();
        assert!(e.to_string().contains("d_max = 3000"), "{e}");
        let e = GuidanceParams::from_toml_str("d_min = 1e-300").unwrap_err();
        assert!(e.to_string().contains("d_min"), "{e}");
        let e = GuidanceParams::from_toml_str("d_mid = 50.0").unwrap_err();
        assert!(e.to_string().contains("d_mid = 50"), "{e}");
        let e = GuidanceParams::from_toml_str("cone_half_angle_deg = 95.0").unwrap_err();
        assert!(e.to_string().contains("cone_half_angle_deg"), "{e}");
        let e = GuidanceParams::from_toml_str("cp_rule = \"sometimes\"").unwrap_err();
        assert!(e.to_string().contains("cp_rule"), "{e}");
        let e = GuidanceParams::from_toml_str("damping = 3.0").unwrap_err();
        assert!(e.to_string().contains("damping"), "{e}");
        let p = GuidanceParams::from_toml_str("c = 0.7\ncp_rule = \"ungated\"").unwrap();
        assert_eq!((p.c, p.cp_rule), (0.7, CpRule::Ungated));
    }

    #[test]
    fn cp_rule_names_agree_on_the_command_line_and_in_files() {
        crate::options::assert_serde_names::<CpRule>();
        crate::options::assert_serde_names::<SvfRotate>();
        assert_eq!(CpRule::Ungated.to_string(), "ungated");
    }
}
