//! The controller's own safety layer after the back-end: the hand-guiding TCP speed limits, the
//! step deadline and the contact gate (`[safety]` in files).

use ivf_ik::settings::check;
use ivf_ik::SettingsError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The reduced TCP speed ISO 10218-1 names for hand guiding (m/s): the largest
/// `tcp_speed_limit` without the opt-out.
pub const HAND_GUIDING_SPEED: f64 = 0.25;
/// The largest `tcp_speed_limit` with `exceed_hand_guiding_speed` (m/s).
pub const MAX_TCP_SPEED_OPT_OUT: f64 = 2.0;

/// What the controller enforces whatever the back-end does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetySettings {
    /// Hand-guiding limit of the TCP's translational speed (m/s), applied after the back-end by
    /// scaling `qdot` uniformly: in (0, 0.25], or up to [`MAX_TCP_SPEED_OPT_OUT`] with
    /// `exceed_hand_guiding_speed`. (ours: 0.25, the reduced speed ISO 10218-1 names for hand
    /// guiding)
    pub tcp_speed_limit: f64,
    /// Allow a `tcp_speed_limit` above the 0.25 m/s hand-guiding speed (a simulation study
    /// of faster motion; never for an arm a person holds). Every output's manifest records it.
    /// (ours: off)
    pub exceed_hand_guiding_speed: bool,
    /// Hand-guiding limit of the TCP's angular speed (rad/s), in (0, pi]. (ours: 1.0)
    pub tcp_angular_speed_limit: f64,
    /// Compute deadline of one control step (us), in (0, 1e6]: a slower step is reported.
    /// (ours: 1000, the 1 kHz period)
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
            exceed_hand_guiding_speed: false,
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

    /// Check every field; the error names the first bad one. Every limit is finite: none can
    /// be switched off.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "safety.contact_force",
            self.contact_force,
            (0.0..=50.0).contains(&self.contact_force),
            "a force in [0, 50] N",
        )?;
        check(
            "safety.contact_torque",
            self.contact_torque,
            (0.0..=5.0).contains(&self.contact_torque),
            "a torque in [0, 5] N m",
        )?;
        let v = self.tcp_speed_limit;
        if self.exceed_hand_guiding_speed {
            check(
                "safety.tcp_speed_limit",
                v,
                v > 0.0 && v <= MAX_TCP_SPEED_OPT_OUT,
                "a speed in (0, 2] m/s (exceed_hand_guiding_speed is on)",
            )?;
        } else {
            check(
                "safety.tcp_speed_limit",
                v,
                v > 0.0 && v <= HAND_GUIDING_SPEED,
                "a speed in (0, 0.25] m/s, the hand-guiding speed (above it only with safety.exceed_hand_guiding_speed = true)",
            )?;
        }
        check(
            "safety.tcp_angular_speed_limit",
            self.tcp_angular_speed_limit,
            self.tcp_angular_speed_limit > 0.0
                && self.tcp_angular_speed_limit <= std::f64::consts::PI,
            "a speed in (0, pi] rad/s",
        )?;
        check(
            "safety.step_deadline_us",
            self.step_deadline_us,
            self.step_deadline_us > 0.0 && self.step_deadline_us <= 1e6,
            "a time in (0, 1e6] us",
        )
    }

    /// The opt-outs of the hand-guiding limits in force, by name (for manifests).
    pub fn opt_outs(&self) -> Vec<&'static str> {
        if self.exceed_hand_guiding_speed && self.tcp_speed_limit > HAND_GUIDING_SPEED {
            vec!["safety.exceed_hand_guiding_speed"]
        } else {
            Vec::new()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_finite_and_the_hand_guiding_speed_needs_the_opt_out() {
        let with = |tcp_speed_limit, exceed_hand_guiding_speed| SafetySettings {
            tcp_speed_limit,
            exceed_hand_guiding_speed,
            ..Default::default()
        };
        assert!(with(0.25, false).validate().is_ok());
        assert!(with(0.25, false).opt_outs().is_empty());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 0.2501, 1e308] {
            let e = with(bad, false).validate().unwrap_err();
            assert_eq!(e.field, "safety.tcp_speed_limit", "{bad}");
        }
        let e = with(0.5, false).validate().unwrap_err().to_string();
        assert!(e.contains("exceed_hand_guiding_speed"), "{e}");
        assert!(with(0.5, true).validate().is_ok());
        assert_eq!(
            with(0.5, true).opt_outs(),
            ["safety.exceed_hand_guiding_speed"]
        );
        for bad in [f64::INFINITY, 2.01] {
            assert!(with(bad, true).validate().is_err(), "{bad}");
        }
        for (s, field) in [
            (
                SafetySettings {
                    step_deadline_us: 1e308,
                    ..Default::default()
                },
                "safety.step_deadline_us",
            ),
            (
                SafetySettings {
                    tcp_angular_speed_limit: f64::INFINITY,
                    ..Default::default()
                },
                "safety.tcp_angular_speed_limit",
            ),
            (
                SafetySettings {
                    contact_force: 1e308,
                    ..Default::default()
                },
                "safety.contact_force",
            ),
        ] {
            assert_eq!(s.validate().unwrap_err().field, field);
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
