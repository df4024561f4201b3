//! The controller's own safety layer after the back-end: the hand-guiding TCP speed limits, the
//! step deadline and the contact gate (`[safety]` in files).

use ivf_ik::settings::check;
use ivf_ik::SettingsError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What the controller enforces whatever the back-end does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetySettings {
    /// Hand-guiding limit of the TCP's translational speed (m/s), applied after the back-end by
    /// scaling `qdot` uniformly; `inf` turns it off. (ours: 0.25, the reduced speed ISO 10218-1
    /// names for hand guiding)
    pub tcp_speed_limit: f64,
    /// Hand-guiding limit of the TCP's angular speed (rad/s); `inf` turns it off. (ours: 1.0)
    pub tcp_angular_speed_limit: f64,
    /// Compute deadline of one control step (us): a slower step is reported. (ours: 1000, the
    /// 1 kHz period)
    pub step_deadline_us: f64,
    /// Hold the robot (zero `qdot`) while the wrench is below the contact gate: with nobody on
    /// the handle, sensor noise must not move the arm. (ours: on)
    pub hold_without_contact: bool,
    /// Contact gate: force (N) from which the operator counts as touching the handle; below the
    /// gate the beta term does not act either. (ours: 0.3, the paper's "even 0.3 N")
    pub contact_force: f64,
    /// Contact gate: torque (N m) from which the operator counts as touching. (ours: 0.03)
    pub contact_torque: f64,
}

impl Default for SafetySettings {
    fn default() -> Self {
        Self {
            tcp_speed_limit: 0.25,
            tcp_angular_speed_limit: 1.0,
            step_deadline_us: 1000.0,
            hold_without_contact: true,
            contact_force: 0.3,
            contact_torque: 0.03,
        }
    }
}

impl SafetySettings {
    /// Whether the operator touches the handle (contact gate, ours from Sec. III-C).
    pub fn in_contact(&self, force: &Vector3<f64>, torque: &Vector3<f64>) -> bool {
        force.norm() >= self.contact_force || torque.norm() >= self.contact_torque
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "safety.contact_force",
            self.contact_force,
            self.contact_force >= 0.0,
            "a force >= 0 (N)",
        )?;
        check(
            "safety.contact_torque",
            self.contact_torque,
            self.contact_torque >= 0.0,
            "a torque >= 0 (N m)",
        )?;
        // Limits may be infinite (off), never zero, negative or NaN.
        for (field, v, expected) in [
            (
                "safety.tcp_speed_limit",
                self.tcp_speed_limit,
                "a speed > 0 (m/s; inf: off)",
            ),
            (
                "safety.tcp_angular_speed_limit",
                self.tcp_angular_speed_limit,
                "a speed > 0 (rad/s; inf: off)",
            ),
            (
                "safety.step_deadline_us",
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
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_may_be_off_but_never_zero_or_nan() {
        let with = |tcp_speed_limit| SafetySettings {
            tcp_speed_limit,
            ..Default::default()
        };
        assert!(with(f64::INFINITY).validate().is_ok());
        for bad in [0.0, -1.0, f64::NAN] {
            let e = with(bad).validate().unwrap_err();
            assert_eq!(e.field, "safety.tcp_speed_limit", "{bad}");
        }
    }

    #[test]
    fn the_gate_opens_at_either_threshold() {
        let s = SafetySettings::default();
        let (f, t) = (Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.03));
        assert!(s.in_contact(&f, &Vector3::zeros()) && s.in_contact(&Vector3::zeros(), &t));
        assert!(!s.in_contact(&(f * 0.99), &(t * 0.99)));
    }
}
