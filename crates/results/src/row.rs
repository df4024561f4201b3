//! The rows a run writes, as types: one trial's row of `trials.csv` ([`TrialRow`], columns
//! documented in `docs/experiments.md`), its compute time ([`StepTiming`], kept out of the
//! metrics because wall-clock time is not reproducible) and a recorded step of
//! `trajectory.csv` ([`TrajectoryRow`]). The simulator fills them; everything after reads them.

use ivf_control::{Backend, Scheme};
use ivf_guidance::GuidanceOutput;
use ivf_kinematics::{so3, Frame, Q7};
use nalgebra::Vector3;
use serde::Serialize;

/// The final zone left out of the approach metric (m): within it `eta_g` points anywhere. (ours)
pub const APPROACH_EXCLUDE_M: f64 = 0.005;

/// Bins of normalised progress in a beta profile.
pub const PROFILE_BINS: usize = 20;

/// The columns of `trials.csv` that measure a trial by a number: what a claim may be judged on.
/// The others identify the trial (`scheme`, `backend`, `subject`, `trial`, `seed`) or are flags
/// (`success`, `timed_out`, `contact_timed_out`).
pub const NUMERIC_METRICS: [&str; 29] = [
    "time_s",
    "position_error_mm",
    "orientation_error_deg",
    "path_length_m",
    "energy_j",
    "energy_approach_j",
    "energy_contact_j",
    "energy_in_place_j",
    "effort_force_ns",
    "effort_torque_nms",
    "rotation_to_do_at_50_deg",
    "rotation_to_do_at_90_deg",
    "infeasible_steps",
    "contact_phase_s",
    "time_after_contact_s",
    "energy_after_contact_j",
    "work_per_metre_j_per_m",
    "beta_term_speed_mm_s",
    "mode_switches",
    "beta_last10_mean_deg",
    "beta_last10_sd_deg",
    "beta_approach_mean_deg",
    "beta_approach_abs_dev_deg",
    "beta_approach_samples_excluded",
    "beta_initial_deg",
    "max_cone_violation_mm",
    "joint_clipping_steps",
    "solver_failures",
    "tcp_limited_steps",
];

/// Per-trial metrics (one CSV row; columns documented in `docs/experiments.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialRow {
    /// Scheme.
    pub scheme: Scheme,
    /// Back-end.
    pub backend: Backend,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Seed of the trial's noise (the same for every scheme: paired trials).
    pub seed: u64,
    /// Final errors within the thresholds, and no time-out.
    pub success: bool,
    /// The operator never judged the target reached.
    pub timed_out: bool,
    /// Time to the operator's stop (s).
    pub time_s: f64,
    /// Final position error (mm).
    pub position_error_mm: f64,
    /// Final orientation error (deg).
    pub orientation_error_deg: f64,
    /// TCP path length (m).
    pub path_length_m: f64,
    /// Work done by the operator's wrench on the robot (J).
    pub energy_j: f64,
    /// The part of `energy_j` done on the approach (J): neither of the two below.
    pub energy_approach_j: f64,
    /// The part of `energy_j` done in the contact phase (J).
    pub energy_contact_j: f64,
    /// The part of `energy_j` done turning in place (J): within [`APPROACH_EXCLUDE_M`] of the
    /// target, or in an S-VF rotation.
    pub energy_in_place_j: f64,
    /// Effort: the integral of the operator's force magnitude over time (N s). (ours)
    pub effort_force_ns: f64,
    /// Effort: the integral of the operator's torque magnitude over time (N m s). (ours)
    pub effort_torque_nms: f64,
    /// True orientation error when the TCP first reached normalised progress `1 - dist/dist0`
    /// of 0.5 (deg; NaN if it never did): the rotation still to do half-way, which the final
    /// error (set by the operator's stop rule) hides. S-VF's is its initial rotation.
    pub rotation_to_do_at_50_deg: f64,
    /// The same at progress 0.9 (deg).
    pub rotation_to_do_at_90_deg: f64,
    /// Control steps whose QP was infeasible (the arm was held).
    pub infeasible_steps: u64,
    /// How long the contact phase lasted (s; 0 for schemes without one): I-VF's and
    /// `ivf-nobeta`'s gentle contact while the robot moves by itself, ended by its criterion or
    /// the subject's patience; for `ivf-nobeta-wait` its partner's.
    pub contact_phase_s: f64,
    /// The contact phase ended at its limit, not by its criterion (the robot never stopped).
    pub contact_timed_out: bool,
    /// `time_s - contact_phase_s` (s): the time the method takes once the wait is over
    /// (censored like `time_s` by a time-out).
    pub time_after_contact_s: f64,
    /// `energy_j - energy_contact_j` (J): the work once the wait is over.
    pub energy_after_contact_j: f64,
    /// The approach's work per metre of TCP path on it (J/m; NaN without an approach).
    pub work_per_metre_j_per_m: f64,
    /// The median speed (mm/s) of the TCP's own motion, apart from what the fixture commands,
    /// over the contact phase: what the beta term moves the robot by while the subject waits
    /// (NaN without a contact phase).
    pub beta_term_speed_mm_s: f64,
    /// S-VF: mode switches made.
    pub mode_switches: u32,
    /// Mean beta over the steps of the last 10 % of the path (deg), equal weight per step: the
    /// paper's wording read literally. The steps crowd where the TCP is slow, near the target,
    /// where beta means nothing, so the summary shows the approach means instead; the column
    /// stays for comparison with that reading.
    pub beta_last10_mean_deg: f64,
    /// Standard deviation of beta over the steps of the last 10 % of the path (deg).
    pub beta_last10_sd_deg: f64,
    /// beta over the approach (deg): samples with normalised progress `1 - dist/dist0` in
    /// [0.9, 1), farther than [`APPROACH_EXCLUDE_M`] from the target, each weighted by the
    /// progress made in its step (dwelling adds nothing).
    pub beta_approach_mean_deg: f64,
    /// `|90 deg - beta|` over the same samples and weights (deg): 60 and 120 deg are equally poor.
    pub beta_approach_abs_dev_deg: f64,
    /// Samples in the progress window left out: within [`APPROACH_EXCLUDE_M`] of the target, or
    /// beta undefined.
    pub beta_approach_samples_excluded: u64,
    /// beta at the start (deg).
    pub beta_initial_deg: f64,
    /// Largest distance outside the cone (mm; 0 when never outside; NaN for Adm).
    pub max_cone_violation_mm: f64,
    /// Control steps in which a joint limit clipped the update.
    pub joint_clipping_steps: u64,
    /// Control steps whose solver did not return a solution, whose step was refused, or whose
    /// output the controller held (the robot did not move).
    pub solver_failures: u64,
    /// Control steps scaled down by the hand-guiding TCP speed limits.
    pub tcp_limited_steps: u64,
    /// Compute time (wall clock, so not reproducible: kept out of the CSV of metrics).
    #[serde(skip)]
    pub timing: StepTiming,
}

/// Compute time of the control steps of a trial, in microseconds: the FK and Jacobian at the
/// step's `q` (timed by the trial) plus the controller step's own `compute_us`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTiming {
    /// Mean.
    pub step_time_mean_us: f64,
    /// Median.
    pub step_time_p50_us: f64,
    /// 99th percentile.
    pub step_time_p99_us: f64,
    /// Largest.
    pub step_time_max_us: f64,
    /// Control steps.
    pub steps: usize,
}

/// Sampling period of the recorded TCP path (s).
pub const PATH_SAMPLE_S: f64 = 0.02;

/// One recorded step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrajectoryRow {
    /// Time (s).
    pub t: f64,
    /// Joint positions.
    pub q: [f64; 7],
    /// TCP position (m).
    pub p: [f64; 3],
    /// TCP orientation as a rotation vector (rad).
    pub r: [f64; 3],
    /// Force (N).
    pub f: [f64; 3],
    /// Torque (N m).
    pub tau: [f64; 3],
    /// Commanded linear velocity (m/s).
    pub v: [f64; 3],
    /// Commanded angular velocity (rad/s).
    pub omega: [f64; 3],
    /// beta (deg; NaN where undefined).
    pub beta_deg: f64,
    /// Cone radius at the TCP (m).
    pub cone_radius: f64,
    /// Distance to the cone axis (m).
    pub dist_axis: f64,
}

impl TrajectoryRow {
    /// The row of a step at time `t` (s) and joint positions `q` with TCP `tcp`, under the
    /// wrench `(f, tau)`, commanded `out`, with beta (deg) before the step.
    pub fn new(
        t: f64,
        q: &Q7,
        tcp: &Frame,
        (f, tau): (&Vector3<f64>, &Vector3<f64>),
        out: &GuidanceOutput,
        beta_deg: f64,
    ) -> Self {
        Self {
            t,
            q: (*q).into(),
            p: tcp.translation.into(),
            r: so3::log(&tcp.rotation).into(),
            f: (*f).into(),
            tau: (*tau).into(),
            v: out.v.into(),
            omega: out.omega.into(),
            beta_deg,
            cone_radius: out.frame.radius,
            dist_axis: out.frame.dist_axis,
        }
    }
}
