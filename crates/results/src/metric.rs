//! Every metric of a trial by one name: its column in `trials.csv` (or `timing.csv`), its label
//! in the summary, its unit, whether a time-out censors it and which way is better. Rows,
//! summaries, paired tables, claims and figures name metrics through this one enum.

use crate::TrialRow;
use serde::Serialize;

/// Which way a metric is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Better {
    /// Smaller is better (a time, an error, an energy).
    Lower,
    /// Larger is better.
    Higher,
    /// Neither (a description of the motion, such as a mean beta).
    Neither,
}

/// A metric of a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// `time_s`: time (s).
    TimeS,
    /// `position_error_mm`: position error (mm).
    PositionErrorMm,
    /// `orientation_error_deg`: orientation error (deg).
    OrientationErrorDeg,
    /// `path_length_m`: path length (m).
    PathLengthM,
    /// `energy_j`: energy (J).
    EnergyJ,
    /// `energy_approach_j`: energy: approach (J).
    EnergyApproachJ,
    /// `energy_contact_j`: energy: contact (J).
    EnergyContactJ,
    /// `energy_in_place_j`: energy: in place (J).
    EnergyInPlaceJ,
    /// `effort_force_ns`: effort |f| dt (N s).
    EffortForceNs,
    /// `effort_torque_nms`: effort |tau| dt (N m s).
    EffortTorqueNms,
    /// `rotation_to_do_at_50_deg`: rotation to do @0.5 (deg).
    RotationToDoAt50Deg,
    /// `rotation_to_do_at_90_deg`: rotation to do @0.9 (deg).
    RotationToDoAt90Deg,
    /// `infeasible_steps`: infeasible steps.
    InfeasibleSteps,
    /// `contact_phase_s`: contact phase (s).
    ContactPhaseS,
    /// `time_after_contact_s`: time after the contact phase (s).
    TimeAfterContactS,
    /// `energy_after_contact_j`: energy after the contact phase (J).
    EnergyAfterContactJ,
    /// `work_per_metre_j_per_m`: work per metre of path on the approach (J/m).
    WorkPerMetreJPerM,
    /// `beta_term_speed_mm_s`: median speed of the TCP's own motion in the contact phase (mm/s).
    BetaTermSpeedMmS,
    /// `mode_switches`: mode switches.
    ModeSwitches,
    /// `beta_last10_mean_deg`: beta last 10 % mean (deg).
    BetaLast10MeanDeg,
    /// `beta_last10_sd_deg`: beta last 10 % sd (deg).
    BetaLast10SdDeg,
    /// `beta_approach_mean_deg`: beta approach mean (deg).
    BetaApproachMeanDeg,
    /// `beta_approach_abs_dev_deg`: beta approach |90-b| (deg).
    BetaApproachAbsDevDeg,
    /// `beta_approach_samples_excluded`: beta approach samples excluded.
    BetaApproachSamplesExcluded,
    /// `beta_initial_deg`: beta initial (deg).
    BetaInitialDeg,
    /// `max_cone_violation_mm`: max cone violation (mm).
    MaxConeViolationMm,
    /// `joint_clipping_steps`: joint clipping steps.
    JointClippingSteps,
    /// `solver_failures`: solver failures.
    SolverFailures,
    /// `tcp_limited_steps`: TCP-limited steps.
    TcpLimitedSteps,
    /// `step_time_p50_us`: step compute p50 (us).
    StepTimeP50Us,
}

impl Metric {
    /// Every metric, in the order of `trials.csv` (the compute time last).
    pub const ALL: [Metric; 30] = [
        Metric::TimeS,
        Metric::PositionErrorMm,
        Metric::OrientationErrorDeg,
        Metric::PathLengthM,
        Metric::EnergyJ,
        Metric::EnergyApproachJ,
        Metric::EnergyContactJ,
        Metric::EnergyInPlaceJ,
        Metric::EffortForceNs,
        Metric::EffortTorqueNms,
        Metric::RotationToDoAt50Deg,
        Metric::RotationToDoAt90Deg,
        Metric::InfeasibleSteps,
        Metric::ContactPhaseS,
        Metric::TimeAfterContactS,
        Metric::EnergyAfterContactJ,
        Metric::WorkPerMetreJPerM,
        Metric::BetaTermSpeedMmS,
        Metric::ModeSwitches,
        Metric::BetaLast10MeanDeg,
        Metric::BetaLast10SdDeg,
        Metric::BetaApproachMeanDeg,
        Metric::BetaApproachAbsDevDeg,
        Metric::BetaApproachSamplesExcluded,
        Metric::BetaInitialDeg,
        Metric::MaxConeViolationMm,
        Metric::JointClippingSteps,
        Metric::SolverFailures,
        Metric::TcpLimitedSteps,
        Metric::StepTimeP50Us,
    ];

    /// Its column (in `trials.csv`; [`Metric::StepTimeP50Us`] is `timing.csv`'s).
    pub fn column(self) -> &'static str {
        match self {
            Metric::TimeS => "time_s",
            Metric::PositionErrorMm => "position_error_mm",
            Metric::OrientationErrorDeg => "orientation_error_deg",
            Metric::PathLengthM => "path_length_m",
            Metric::EnergyJ => "energy_j",
            Metric::EnergyApproachJ => "energy_approach_j",
            Metric::EnergyContactJ => "energy_contact_j",
            Metric::EnergyInPlaceJ => "energy_in_place_j",
            Metric::EffortForceNs => "effort_force_ns",
            Metric::EffortTorqueNms => "effort_torque_nms",
            Metric::RotationToDoAt50Deg => "rotation_to_do_at_50_deg",
            Metric::RotationToDoAt90Deg => "rotation_to_do_at_90_deg",
            Metric::InfeasibleSteps => "infeasible_steps",
            Metric::ContactPhaseS => "contact_phase_s",
            Metric::TimeAfterContactS => "time_after_contact_s",
            Metric::EnergyAfterContactJ => "energy_after_contact_j",
            Metric::WorkPerMetreJPerM => "work_per_metre_j_per_m",
            Metric::BetaTermSpeedMmS => "beta_term_speed_mm_s",
            Metric::ModeSwitches => "mode_switches",
            Metric::BetaLast10MeanDeg => "beta_last10_mean_deg",
            Metric::BetaLast10SdDeg => "beta_last10_sd_deg",
            Metric::BetaApproachMeanDeg => "beta_approach_mean_deg",
            Metric::BetaApproachAbsDevDeg => "beta_approach_abs_dev_deg",
            Metric::BetaApproachSamplesExcluded => "beta_approach_samples_excluded",
            Metric::BetaInitialDeg => "beta_initial_deg",
            Metric::MaxConeViolationMm => "max_cone_violation_mm",
            Metric::JointClippingSteps => "joint_clipping_steps",
            Metric::SolverFailures => "solver_failures",
            Metric::TcpLimitedSteps => "tcp_limited_steps",
            Metric::StepTimeP50Us => "step_time_p50_us",
        }
    }

    /// Its label in the summary and paired tables.
    pub fn label(self) -> &'static str {
        match self {
            Metric::TimeS => "time (s)",
            Metric::PositionErrorMm => "position error (mm)",
            Metric::OrientationErrorDeg => "orientation error (deg)",
            Metric::PathLengthM => "path length (m)",
            Metric::EnergyJ => "energy (J)",
            Metric::EnergyApproachJ => "energy: approach (J)",
            Metric::EnergyContactJ => "energy: contact (J)",
            Metric::EnergyInPlaceJ => "energy: in place (J)",
            Metric::EffortForceNs => "effort |f| dt (N s)",
            Metric::EffortTorqueNms => "effort |tau| dt (N m s)",
            Metric::RotationToDoAt50Deg => "rotation to do @0.5 (deg)",
            Metric::RotationToDoAt90Deg => "rotation to do @0.9 (deg)",
            Metric::InfeasibleSteps => "infeasible steps",
            Metric::ContactPhaseS => "contact phase (s)",
            Metric::TimeAfterContactS => "time after contact (s)",
            Metric::EnergyAfterContactJ => "energy after contact (J)",
            Metric::WorkPerMetreJPerM => "approach work (J/m)",
            Metric::BetaTermSpeedMmS => "beta term speed (mm/s)",
            Metric::ModeSwitches => "mode switches",
            Metric::BetaLast10MeanDeg => "beta last 10 % mean (deg)",
            Metric::BetaLast10SdDeg => "beta last 10 % sd (deg)",
            Metric::BetaApproachMeanDeg => "beta approach mean (deg)",
            Metric::BetaApproachAbsDevDeg => "beta approach |90-b| (deg)",
            Metric::BetaApproachSamplesExcluded => "beta approach samples excluded",
            Metric::BetaInitialDeg => "beta initial (deg)",
            Metric::MaxConeViolationMm => "max cone violation (mm)",
            Metric::JointClippingSteps => "joint clipping steps",
            Metric::SolverFailures => "solver failures",
            Metric::TcpLimitedSteps => "TCP-limited steps",
            Metric::StepTimeP50Us => "step compute p50 (us)",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::TimeS => "s",
            Metric::PositionErrorMm => "mm",
            Metric::OrientationErrorDeg => "deg",
            Metric::PathLengthM => "m",
            Metric::EnergyJ => "J",
            Metric::EnergyApproachJ => "J",
            Metric::EnergyContactJ => "J",
            Metric::EnergyInPlaceJ => "J",
            Metric::EffortForceNs => "N s",
            Metric::EffortTorqueNms => "N m s",
            Metric::RotationToDoAt50Deg => "deg",
            Metric::RotationToDoAt90Deg => "deg",
            Metric::InfeasibleSteps => "steps",
            Metric::ContactPhaseS => "s",
            Metric::TimeAfterContactS => "s",
            Metric::EnergyAfterContactJ => "J",
            Metric::WorkPerMetreJPerM => "J/m",
            Metric::BetaTermSpeedMmS => "mm/s",
            Metric::ModeSwitches => "switches",
            Metric::BetaLast10MeanDeg => "deg",
            Metric::BetaLast10SdDeg => "deg",
            Metric::BetaApproachMeanDeg => "deg",
            Metric::BetaApproachAbsDevDeg => "deg",
            Metric::BetaApproachSamplesExcluded => "samples",
            Metric::BetaInitialDeg => "deg",
            Metric::MaxConeViolationMm => "mm",
            Metric::JointClippingSteps => "steps",
            Metric::SolverFailures => "steps",
            Metric::TcpLimitedSteps => "steps",
            Metric::StepTimeP50Us => "us",
        }
    }

    /// The flag column of `trials.csv` that censors it (a time that ran into its time-out), if
    /// any: such a value is a lower bound, not a measurement.
    pub fn censored_by(self) -> Option<&'static str> {
        match self {
            Metric::TimeS => Some("timed_out"),
            Metric::PositionErrorMm => None,
            Metric::OrientationErrorDeg => None,
            Metric::PathLengthM => None,
            Metric::EnergyJ => None,
            Metric::EnergyApproachJ => None,
            Metric::EnergyContactJ => None,
            Metric::EnergyInPlaceJ => None,
            Metric::EffortForceNs => None,
            Metric::EffortTorqueNms => None,
            Metric::RotationToDoAt50Deg => None,
            Metric::RotationToDoAt90Deg => None,
            Metric::InfeasibleSteps => None,
            Metric::ContactPhaseS => Some("contact_timed_out"),
            Metric::TimeAfterContactS => Some("timed_out"),
            Metric::EnergyAfterContactJ => None,
            Metric::WorkPerMetreJPerM => None,
            Metric::BetaTermSpeedMmS => None,
            Metric::ModeSwitches => None,
            Metric::BetaLast10MeanDeg => None,
            Metric::BetaLast10SdDeg => None,
            Metric::BetaApproachMeanDeg => None,
            Metric::BetaApproachAbsDevDeg => None,
            Metric::BetaApproachSamplesExcluded => None,
            Metric::BetaInitialDeg => None,
            Metric::MaxConeViolationMm => None,
            Metric::JointClippingSteps => None,
            Metric::SolverFailures => None,
            Metric::TcpLimitedSteps => None,
            Metric::StepTimeP50Us => None,
        }
    }

    /// Whether trial `m`'s value of it is censored (a lower bound: its time ran into a
    /// time-out).
    pub fn is_censored(self, m: &TrialRow) -> bool {
        match self.censored_by() {
            Some("timed_out") => m.timed_out,
            Some("contact_timed_out") => m.contact_timed_out,
            _ => false,
        }
    }

    /// Whether a time-out censors it.
    pub fn is_censorable_time(self) -> bool {
        self.censored_by().is_some()
    }

    /// Which way is better.
    pub fn better(self) -> Better {
        match self {
            Metric::TimeS => Better::Lower,
            Metric::PositionErrorMm => Better::Lower,
            Metric::OrientationErrorDeg => Better::Lower,
            Metric::PathLengthM => Better::Lower,
            Metric::EnergyJ => Better::Lower,
            Metric::EnergyApproachJ => Better::Lower,
            Metric::EnergyContactJ => Better::Lower,
            Metric::EnergyInPlaceJ => Better::Lower,
            Metric::EffortForceNs => Better::Lower,
            Metric::EffortTorqueNms => Better::Lower,
            Metric::RotationToDoAt50Deg => Better::Lower,
            Metric::RotationToDoAt90Deg => Better::Lower,
            Metric::InfeasibleSteps => Better::Lower,
            Metric::ContactPhaseS => Better::Lower,
            Metric::TimeAfterContactS => Better::Lower,
            Metric::EnergyAfterContactJ => Better::Lower,
            Metric::WorkPerMetreJPerM => Better::Lower,
            Metric::BetaTermSpeedMmS => Better::Neither,
            Metric::ModeSwitches => Better::Lower,
            Metric::BetaLast10MeanDeg => Better::Neither,
            Metric::BetaLast10SdDeg => Better::Lower,
            Metric::BetaApproachMeanDeg => Better::Neither,
            Metric::BetaApproachAbsDevDeg => Better::Lower,
            Metric::BetaApproachSamplesExcluded => Better::Neither,
            Metric::BetaInitialDeg => Better::Neither,
            Metric::MaxConeViolationMm => Better::Lower,
            Metric::JointClippingSteps => Better::Lower,
            Metric::SolverFailures => Better::Lower,
            Metric::TcpLimitedSteps => Better::Lower,
            Metric::StepTimeP50Us => Better::Lower,
        }
    }

    /// Whether `trials.csv` has it as a column (the compute time is in `timing.csv`: wall clock,
    /// not reproducible).
    pub fn in_trials_csv(self) -> bool {
        self != Metric::StepTimeP50Us
    }

    /// Its value in a trial's metrics (counts as numbers; NaN where undefined).
    pub fn value(self, m: &TrialRow) -> f64 {
        match self {
            Metric::TimeS => m.time_s,
            Metric::PositionErrorMm => m.position_error_mm,
            Metric::OrientationErrorDeg => m.orientation_error_deg,
            Metric::PathLengthM => m.path_length_m,
            Metric::EnergyJ => m.energy_j,
            Metric::EnergyApproachJ => m.energy_approach_j,
            Metric::EnergyContactJ => m.energy_contact_j,
            Metric::EnergyInPlaceJ => m.energy_in_place_j,
            Metric::EffortForceNs => m.effort_force_ns,
            Metric::EffortTorqueNms => m.effort_torque_nms,
            Metric::RotationToDoAt50Deg => m.rotation_to_do_at_50_deg,
            Metric::RotationToDoAt90Deg => m.rotation_to_do_at_90_deg,
            Metric::InfeasibleSteps => m.infeasible_steps as f64,
            Metric::ContactPhaseS => m.contact_phase_s,
            Metric::TimeAfterContactS => m.time_after_contact_s,
            Metric::EnergyAfterContactJ => m.energy_after_contact_j,
            Metric::WorkPerMetreJPerM => m.work_per_metre_j_per_m,
            Metric::BetaTermSpeedMmS => m.beta_term_speed_mm_s,
            Metric::ModeSwitches => f64::from(m.mode_switches),
            Metric::BetaLast10MeanDeg => m.beta_last10_mean_deg,
            Metric::BetaLast10SdDeg => m.beta_last10_sd_deg,
            Metric::BetaApproachMeanDeg => m.beta_approach_mean_deg,
            Metric::BetaApproachAbsDevDeg => m.beta_approach_abs_dev_deg,
            Metric::BetaApproachSamplesExcluded => m.beta_approach_samples_excluded as f64,
            Metric::BetaInitialDeg => m.beta_initial_deg,
            Metric::MaxConeViolationMm => m.max_cone_violation_mm,
            Metric::JointClippingSteps => m.joint_clipping_steps as f64,
            Metric::SolverFailures => m.solver_failures as f64,
            Metric::TcpLimitedSteps => m.tcp_limited_steps as f64,
            Metric::StepTimeP50Us => m.timing.step_time_p50_us,
        }
    }

    /// The metric of a column name.
    pub fn from_column(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.column() == name)
    }

    /// The metric of a summary label.
    pub fn from_label(label: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.label() == label)
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.column())
    }
}

impl Serialize for Metric {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.column())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_summary_label_fits_the_tables_label_column() {
        let shown = crate::report::SUMMARY_METRICS
            .iter()
            .chain(&crate::report::PAIRED_METRICS);
        for &m in shown {
            assert!(m.label().len() <= 26, "{m}: {:?}", m.label());
        }
    }

    #[test]
    fn the_columns_are_the_numeric_columns_of_the_rows_in_their_order() {
        let columns: Vec<&str> = Metric::ALL
            .iter()
            .filter(|m| m.in_trials_csv())
            .map(|m| m.column())
            .collect();
        assert_eq!(columns, crate::row::NUMERIC_METRICS);
    }

    #[test]
    fn names_and_labels_are_unique_and_found_again() {
        for m in Metric::ALL {
            assert_eq!(Metric::from_column(m.column()), Some(m));
            assert_eq!(Metric::from_label(m.label()), Some(m));
            assert_eq!(m.to_string(), m.column());
        }
        assert_eq!(Metric::from_column("scheme"), None);
        assert!(Metric::TimeS.is_censorable_time() && Metric::ContactPhaseS.is_censorable_time());
        assert!(!Metric::EnergyJ.is_censorable_time());
        assert_eq!(Metric::TimeS.better(), Better::Lower);
    }
}
