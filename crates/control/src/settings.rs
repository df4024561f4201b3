//! One control loop's configuration, one part per concern: the loop's timing (`[loop]`), the
//! safety layer (`[safety]`), the back-end's formulation (`[ik]`), the beta term (`[beta]`) and
//! the QP solvers (`[solver.*]`).

use crate::safety::SafetySettings;
use crate::solver_settings::SolverSettings;
use ivf_ik::{BackendSettings, BetaTermSettings, IkSettings, LoopSettings, SettingsError};
use serde::{Deserialize, Serialize};

/// Everything a [`Controller`](crate::Controller) is configured with beside its robot, fixture,
/// scheme and back-end.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSettings {
    /// The loop's timing.
    #[serde(rename = "loop")]
    pub control_loop: LoopSettings,
    /// The safety layer after the back-end.
    pub safety: SafetySettings,
    /// The back-end's formulation.
    pub ik: IkSettings,
    /// The beta term.
    pub beta: BetaTermSettings,
    /// The QP solvers' settings.
    pub solver: SolverSettings,
}

impl ControlSettings {
    /// Check every part; the error names the first bad field with its table.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.backend_settings().validate()?;
        self.safety.validate()?;
        // The beta term moves the TCP no faster than the limit that would scale it anyway.
        ivf_ik::settings::check(
            "beta.xdot_dmax",
            self.beta.xdot_dmax,
            self.beta.xdot_dmax <= self.safety.tcp_speed_limit,
            "a speed >= 0 (m/s), at most safety.tcp_speed_limit",
        )?;
        self.solver.validate()
    }

    /// What the back-end reads.
    pub fn backend_settings(&self) -> BackendSettings {
        BackendSettings {
            control_loop: self.control_loop.clone(),
            ik: self.ik.clone(),
            beta: self.beta.clone(),
        }
    }

    /// Settings from TOML text (the tables above at its top level).
    pub fn from_toml_str(text: &str) -> Result<Self, SettingsFileError> {
        from_toml_checked(text)
    }
}

/// TOML text that holds the control tables (a settings file, an experiment file) as `T`. Its
/// errors give the place (line and column) and what is wrong, never the line itself.
pub fn from_toml_checked<T: serde::de::DeserializeOwned>(
    text: &str,
) -> Result<T, SettingsFileError> {
    toml::from_str(text)
        .map_err(|e| SettingsFileError::Toml(ivf_kinematics::input_file::toml_error(&e, text)))
}

/// A settings file that could not be read as [`ControlSettings`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsFileError {
    /// Not TOML, an unknown key or a value of the wrong type: where and what (the file's line
    /// itself is not quoted).
    #[error("{0}")]
    Toml(String),
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_ik::{Hessian, MuRule};

    #[test]
    fn each_table_sets_its_own_part() {
        let s = ControlSettings::from_toml_str(
            "[loop]\nperiod = 0.002\n[safety]\nhold_without_contact = false\n[ik]\nhessian = \"numeric\"\n[beta]\nmu_rule = \"one-sided\"\n[solver.goldfarb-idnani]\nmax_iter = 20",
        )
        .unwrap();
        assert_eq!(s.control_loop.period, 0.002);
        assert!(!s.safety.hold_without_contact);
        assert_eq!(s.ik.hessian, Hessian::Numeric);
        assert_eq!(s.beta.mu_rule, MuRule::OneSided);
        assert_eq!(s.solver.goldfarb_idnani.max_iter, 20);
        s.validate().unwrap();
        assert_eq!(
            ControlSettings::from_toml_str("").unwrap(),
            ControlSettings::default()
        );
    }

    #[test]
    fn an_unknown_key_is_refused_with_its_place() {
        for (text, says) in [
            ("[ik]\nhold_without_contact = false", "hold_without_contact"),
            ("[ik]\nmu_rule = \"one-sided\"", "mu_rule"),
            ("[ik]\njoint_limit = true", "joint_limit"),
        ] {
            let e = ControlSettings::from_toml_str(text)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(says) && e.starts_with("line 2, column 1"),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn the_first_bad_field_is_named_with_its_table() {
        let mut s = ControlSettings::default();
        s.safety.step_deadline_us = 0.0;
        assert_eq!(s.validate().unwrap_err().field, "safety.step_deadline_us");
        s = ControlSettings::default();
        s.beta.k = f64::NAN;
        assert_eq!(s.validate().unwrap_err().field, "beta.k");
    }
}
