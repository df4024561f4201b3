//! The rows of `ivf-results` that a finished trial gives beside its own row: its beta profile
//! (`profiles.csv`), its sampled TCP path (`paths.csv`), and
//! the fixture geometry of an experiment that the manifest records for the path figure.

use crate::trial::TrialResult;
use crate::Experiment;
use ivf_kinematics::{so3, Robot7};
use ivf_results::row::{PATH_SAMPLE_S, PROFILE_BINS};
use ivf_results::rows::{Geometry, PathRow, ProfileRow};

/// Profile rows of every trial.
pub fn profile_rows(results: &[TrialResult]) -> Vec<ProfileRow> {
    let w = 1.0 / PROFILE_BINS as f64;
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
