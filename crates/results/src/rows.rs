//! The side files of an experiment folder, row by row: compute times (`timing.csv`), beta
//! profiles (`profiles.csv`), sampled TCP paths (`paths.csv`), per-trial trajectories, and the
//! fixture geometry the manifest records for the path figure.

use crate::row::{TrajectoryRow, TrialRow};
use ivf_control::{Backend, Scheme};
use serde::{Deserialize, Serialize};

/// One row of `<experiment>_timing.csv`: compute time of a trial's control steps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingRow {
    /// Scheme.
    pub scheme: Scheme,
    /// Back-end.
    pub backend: Backend,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Mean step time (us).
    pub step_time_mean_us: f64,
    /// Median step time (us).
    pub step_time_p50_us: f64,
    /// 99th percentile of the step time (us).
    pub step_time_p99_us: f64,
    /// Largest step time (us).
    pub step_time_max_us: f64,
    /// Control steps.
    pub steps: usize,
}

impl From<&TrialRow> for TimingRow {
    fn from(m: &TrialRow) -> Self {
        Self {
            scheme: m.scheme,
            backend: m.backend,
            subject: m.subject,
            trial: m.trial,
            step_time_mean_us: m.timing.step_time_mean_us,
            step_time_p50_us: m.timing.step_time_p50_us,
            step_time_p99_us: m.timing.step_time_p99_us,
            step_time_max_us: m.timing.step_time_max_us,
            steps: m.timing.steps,
        }
    }
}

/// Column names of a trajectory CSV (the vectors of [`TrajectoryRow`] flattened: `q0..q6`, ...).
pub fn trajectory_header() -> Vec<String> {
    let mut header = vec!["t".to_string()];
    for (name, n) in [
        ("q", 7),
        ("p", 3),
        ("r", 3),
        ("f", 3),
        ("tau", 3),
        ("v", 3),
        ("omega", 3),
    ] {
        header.extend((0..n).map(|i| format!("{name}{i}")));
    }
    header.extend(["beta_deg", "cone_radius", "dist_axis"].map(String::from));
    header
}

/// One trajectory row as numbers, in the order of [`trajectory_header`].
pub fn trajectory_record(s: &TrajectoryRow) -> Vec<f64> {
    let mut row = vec![s.t];
    for a in [&s.q[..], &s.p, &s.r, &s.f, &s.tau, &s.v, &s.omega] {
        row.extend_from_slice(a);
    }
    row.extend([s.beta_deg, s.cone_radius, s.dist_axis]);
    row
}

/// One bin of one trial's beta profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileRow {
    /// Scheme name.
    pub scheme: String,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Lower edge of the progress bin.
    pub progress_lo: f64,
    /// Upper edge of the progress bin.
    pub progress_hi: f64,
    /// Mean beta of the steps in the bin (deg; empty when none).
    pub beta_deg: Option<f64>,
}

/// One sample of a trial's TCP path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathRow {
    /// Scheme name.
    pub scheme: String,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Time (s).
    pub t_s: f64,
    /// TCP position, base frame (m).
    pub x: f64,
    /// TCP position, base frame (m).
    pub y: f64,
    /// TCP position, base frame (m).
    pub z: f64,
}

/// The fixture of an experiment: where the cone starts, its apex (the target) and half-angle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Fixture start `p_i` (TCP at `q0`, m).
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub start: [f64; 3],
    /// Target position `p_g` (m).
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub target: [f64; 3],
    /// Target orientation as a rotation vector (rad).
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub target_rotation_vector: [f64; 3],
    /// Cone half-angle phi (deg).
    pub cone_half_angle_deg: f64,
}
