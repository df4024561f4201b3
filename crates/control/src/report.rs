//! One step's report: the diagnostics of a control step by name, built once from the step's
//! output and given the same way by `ivf step --json`, the Python `Controller.step` and anyone
//! else who prints a step.

use ivf_ik::{BetaTermState, StepDiagnostics};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// A value of a [`StepReport`] entry.
#[derive(Clone, Debug, PartialEq)]
pub enum ReportValue {
    /// A number (NaN where undefined).
    Number(f64),
    /// A count.
    Count(u32),
    /// A flag.
    Flag(bool),
    /// A name or a message.
    Text(String),
    /// Not defined for this step (beta where the fixture gives none).
    Missing,
}

/// The diagnostics of a step as text, for a person: beta and its term, the solve, the
/// residuals, the convexification and the velocity scale.
pub fn diagnostics_text(d: &StepDiagnostics) -> String {
    let mut t = format!(
        "beta before: {}\n",
        d.beta_before
            .map_or("undefined".into(), |b| format!("{:.4} deg", b.to_degrees()))
    );
    t += &format!("beta term: {}", d.beta_term.name());
    if let BetaTermState::Undefined(e) = d.beta_term {
        t += &format!(" ({e})");
    }
    t += &format!(
        "\nstatus: {}  iterations: {}  solve time: {:.2} us\n",
        d.status.name(),
        d.iterations,
        d.solve_time.as_secs_f64() * 1e6
    );
    t += &format!(
        "equality residual: {:.3e}  delta/h bound margin: {:.3e}  mu: {:.4}\n",
        d.equality_residual, d.bound_margin, d.mu
    );
    t += &format!(
        "convexified: {}  pinv lambda^2: {:.3e}  velocity scale: {:.4}",
        d.convexification.clipped, d.pinv_lambda_sq, d.velocity_scale
    );
    t
}

/// The diagnostics of one control step, in a fixed order of names.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    entries: Vec<(&'static str, ReportValue)>,
}

impl StepReport {
    /// The report of a step's diagnostics.
    pub fn of(d: &StepDiagnostics) -> Self {
        use ReportValue::*;
        let entries = vec![
            (
                "beta_before_deg",
                d.beta_before.map_or(Missing, |b| Number(b.to_degrees())),
            ),
            ("beta_term", Text(d.beta_term.name().into())),
            (
                "beta_undefined",
                match d.beta_term {
                    BetaTermState::Undefined(e) => Text(e.to_string()),
                    _ => Missing,
                },
            ),
            ("status", Text(d.status.name().into())),
            ("iterations", Count(d.iterations)),
            ("solve_time_us", Number(d.solve_time.as_secs_f64() * 1e6)),
            ("equality_residual", Number(d.equality_residual)),
            ("bound_margin", Number(d.bound_margin)),
            ("mu", Number(d.mu)),
            ("convexified", Flag(d.convexification.clipped)),
            (
                "min_eigenvalue",
                d.convexification.min_eigenvalue.map_or(Missing, Number),
            ),
            ("pinv_lambda_sq", Number(d.pinv_lambda_sq)),
            ("velocity_scale", Number(d.velocity_scale)),
        ];
        StepReport { entries }
    }

    /// The entries by name, in order.
    pub fn entries(&self) -> &[(&'static str, ReportValue)] {
        &self.entries
    }

    /// The value named `name`.
    pub fn get(&self, name: &str) -> Option<&ReportValue> {
        self.entries
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
    }
}

impl Serialize for StepReport {
    /// A map in the entries' order; a missing value (and a NaN, as JSON has none) is `null`.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.entries.len()))?;
        for (k, v) in &self.entries {
            match v {
                ReportValue::Number(x) => m.serialize_entry(k, x)?,
                ReportValue::Count(n) => m.serialize_entry(k, n)?,
                ReportValue::Flag(b) => m.serialize_entry(k, b)?,
                ReportValue::Text(t) => m.serialize_entry(k, t)?,
                ReportValue::Missing => m.serialize_entry(k, &None::<f64>)?,
            }
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_diagnostic_is_reported_once_in_order() {
        use crate::{Backend, ControlSettings, Controller, Scheme, SvfMode};
        use ivf_guidance::{Guidance, GuidanceParams, Target};
        use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Q7};
        use nalgebra::Vector3;
        let robot = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]);
        let mut kin = KinematicsData::new(&robot);
        robot.forward_kinematics(&q, &mut kin);
        let p = kin.tcp.translation;
        // The target at the start: beta is undefined there.
        let target = Target {
            position: p,
            rotation: kin.tcp.rotation,
        };
        let g = Guidance::new(
            GuidanceParams::default(),
            &(p - Vector3::new(0.1, 0.0, 0.0)),
            target,
        )
        .unwrap();
        let c = Controller::new(
            &robot,
            g,
            Scheme::Ivf,
            Backend::QP_GOLDFARB_IDNANI,
            ControlSettings::default(),
        )
        .unwrap();
        let o = c
            .step(
                &mut c.workspace(),
                &q,
                &Vector3::new(5.0, 0.0, 0.0),
                &Vector3::zeros(),
                SvfMode::Translate,
            )
            .unwrap();
        let d = o.diagnostics;
        let r = StepReport::of(&d);
        let names: Vec<&str> = r.entries().iter().map(|(n, _)| *n).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len());
        assert_eq!(names.len(), 13);
        let json = serde_json::to_value(&r).unwrap();
        let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 13);
        assert_eq!(json["status"], d.status.name());
        assert_eq!(json["iterations"], d.iterations);
        match d.beta_before {
            None => assert!(json["beta_before_deg"].is_null()),
            Some(b) => assert_eq!(
                r.get("beta_before_deg"),
                Some(&ReportValue::Number(b.to_degrees()))
            ),
        }
    }
}
