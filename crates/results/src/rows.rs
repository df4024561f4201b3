//! The side files of an experiment folder, row by row: compute times (`timing.csv`), beta
//! profiles (`profiles.csv`), sampled TCP paths (`paths.csv`), per-trial trajectories, and the
//! fixture geometry the manifest records for the path figure.

use ivf_control::{Backend, Scheme};
use ivf_kinematics::{so3, Robot7};
use ivf_sim::trial::{TrajectoryRow, TrialMetrics, TrialResult, PATH_SAMPLE_S};
use ivf_sim::Experiment;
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

impl From<&TrialMetrics> for TimingRow {
    fn from(m: &TrialMetrics) -> Self {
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

/// Profile rows of every trial.
pub fn profile_rows(results: &[ivf_sim::trial::TrialResult]) -> Vec<ProfileRow> {
    let w = 1.0 / ivf_sim::trial::PROFILE_BINS as f64;
    results
        .iter()
        .flat_map(|r| {
            let m = &r.metrics;
            r.beta_profile
                .iter()
                .enumerate()
                .map(move |(k, &b)| ProfileRow {
                    scheme: m.scheme.name().to_string(),
                    subject: m.subject,
                    trial: m.trial,
                    progress_lo: k as f64 * w,
                    progress_hi: (k + 1) as f64 * w,
                    beta_deg: b.is_finite().then_some(b),
                })
        })
        .collect()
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

/// Path rows of trial 0 of the first `per_scheme` subjects of every scheme.
pub fn path_rows(results: &[TrialResult], per_scheme: usize) -> Vec<PathRow> {
    results
        .iter()
        .filter(|r| r.metrics.trial == 0 && r.metrics.subject < per_scheme)
        .flat_map(|r| {
            let m = &r.metrics;
            let n = r.tcp_path.len();
            r.tcp_path.iter().enumerate().map(move |(k, p)| PathRow {
                scheme: m.scheme.name().to_string(),
                subject: m.subject,
                trial: m.trial,
                // The last sample is the final pose, not on the sampling grid.
                t_s: if k + 1 == n {
                    m.time_s
                } else {
                    k as f64 * PATH_SAMPLE_S
                },
                x: p[0],
                y: p[1],
                z: p[2],
            })
        })
        .collect()
}

/// The fixture geometry of `e` on `robot` (for the manifest).
pub fn geometry(e: &Experiment, robot: &Robot7) -> Geometry {
    let t = e.target_pose(robot);
    Geometry {
        start: ivf_control::start_pose(robot, &e.q0()).translation.into(),
        target: t.position.into(),
        target_rotation_vector: so3::log(&t.rotation).into(),
        cone_half_angle_deg: e.guidance.cone_half_angle_deg,
    }
}
