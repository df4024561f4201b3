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
    /// Time the back-end's solve on its own ([`BackendSettings::time_solve`]); instrumentation,
    /// not read from files.
    #[serde(skip)]
    pub time_solve: bool,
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
            time_solve: self.time_solve,
        }
    }

    /// Settings from TOML text (the tables above at its top level); keys of the earlier flat
    /// `[ik]` table are refused with their new place ([`moved_key`]).
    pub fn from_toml_str(text: &str) -> Result<Self, SettingsFileError> {
        from_toml_checked(text)
    }
}

/// TOML text that holds the control tables (a settings file, an experiment file) as `T`; keys of
/// the earlier flat `[ik]` table are refused with their new place ([`moved_key`]). The typed
/// parse reads the text itself, so its errors keep their line and column.
pub fn from_toml_checked<T: serde::de::DeserializeOwned>(
    text: &str,
) -> Result<T, SettingsFileError> {
    let at = |e: toml::de::Error| {
        SettingsFileError::Toml(ivf_kinematics::input_file::toml_error(&e, text))
    };
    let table: toml::Table = toml::from_str(text).map_err(at)?;
    if let Some(moved) = moved_key(&table) {
        return Err(SettingsFileError::Moved(moved));
    }
    toml::from_str(text).map_err(at)
}

/// A settings file that could not be read as [`ControlSettings`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsFileError {
    /// Not TOML, an unknown key or a value of the wrong type: where and what (the file's line
    /// itself is not quoted).
    #[error("{0}")]
    Toml(String),
    /// A key of the earlier flat `[ik]` table, with where it went.
    #[error("{0}")]
    Moved(String),
}

/// Where each key of the earlier flat `[ik]` table now lives.
pub const MOVED_IK_KEYS: [(&str, &str); 14] = [
    ("period", "loop.period"),
    ("k", "beta.k"),
    ("beta_rule", "beta.rule"),
    ("gradient", "beta.gradient"),
    ("beta_fade_radius", "beta.fade_radius"),
    ("xdot_dmax", "beta.xdot_dmax"),
    ("mu_eps", "beta.mu_eps"),
    ("mu_rule", "beta.mu_rule"),
    ("hessian_method", "ik.hessian (\"analytic\" or \"numeric\")"),
    ("tcp_speed_limit", "safety.tcp_speed_limit"),
    ("tcp_angular_speed_limit", "safety.tcp_angular_speed_limit"),
    ("step_deadline_us", "safety.step_deadline_us"),
    ("hold_without_contact", "safety.hold_without_contact"),
    ("contact_force", "safety.contact_force"),
];

/// A message naming the new place of the first key of `doc`'s `[ik]` table that has moved
/// (also `contact_torque`, `time_solve` and `hessian = "on"`); `None` when none has.
pub fn moved_key(doc: &toml::Table) -> Option<String> {
    let ik = doc.get("ik")?.as_table()?;
    if let Some((old, new)) = MOVED_IK_KEYS.iter().find(|(old, _)| ik.contains_key(*old)) {
        return Some(format!("ik.{old} has moved: write it as {new}"));
    }
    if ik.contains_key("contact_torque") {
        return Some("ik.contact_torque has moved: write it as safety.contact_torque".into());
    }
    if ik.contains_key("time_solve") {
        return Some(
            "ik.time_solve is no longer a setting: `ivf step` times the solve, the loop does not"
                .into(),
        );
    }
    if ik.get("hessian").and_then(|v| v.as_str()) == Some("on") {
        return Some(
            "ik.hessian = \"on\" is now ik.hessian = \"analytic\" (or \"numeric\", formerly hessian_method)"
                .into(),
        );
    }
    None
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
    fn old_flat_keys_say_where_they_went() {
        for (text, says) in [
            (
                "[ik]\nhold_without_contact = false",
                "safety.hold_without_contact",
            ),
            ("[ik]\nmu_rule = \"one-sided\"", "beta.mu_rule"),
            ("[ik]\nperiod = 0.001", "loop.period"),
            ("[ik]\nhessian = \"on\"", "\"analytic\""),
            ("[ik]\ncontact_torque = 0.1", "safety.contact_torque"),
        ] {
            let e = ControlSettings::from_toml_str(text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{text}: {e}");
        }
        let e = ControlSettings::from_toml_str("[ik]\njoint_limit = true").unwrap_err();
        assert!(e.to_string().contains("joint_limit"), "{e}");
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
