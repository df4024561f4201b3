//! The data the figures are drawn from, as `ivf experiment` writes it and `ivf report` reads it:
//! per-trial beta profiles (`NAME_profiles.csv`), sampled TCP paths (`NAME_paths.csv`) and the
//! fixture geometry (in `NAME_manifest.json`).

use ivf_harness::Error;
use ivf_kinematics::{so3, Robot7};
use ivf_sim::trial::{TrialResult, PATH_SAMPLE_S};
use ivf_sim::Experiment;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use ivf_results::report::{profile_rows, ProfileRow};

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

/// The fixture geometry of `e` on `robot`, as JSON for the manifest.
pub fn geometry(e: &Experiment, robot: &Robot7) -> serde_json::Value {
    let t = e.target_pose(robot);
    let g = Geometry {
        start: ivf_control::start_pose(robot, &e.q0()).translation.into(),
        target: t.position.into(),
        target_rotation_vector: so3::log(&t.rotation).into(),
        cone_half_angle_deg: e.guidance.cone_half_angle_deg,
    };
    serde_json::to_value(g).expect("geometry serialises")
}

/// Read every row of a CSV file; the error names the file and the row.
pub fn read_csv<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>, Error> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| Error::input(format!("cannot read {}: {e}", path.display())))?;
    let header = r
        .headers()
        .map_err(|e| Error::input(format!("{}: no header row: {e}", path.display())))?
        .clone();
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let malformed = |e: &dyn std::fmt::Display| {
            Error::input(format!(
                "{}: row {} is malformed: {e}",
                path.display(),
                i + 1
            ))
        };
        let rec = rec.map_err(|e| malformed(&e))?;
        // A figure maps every value to pixels; a value beyond any measured quantity is refused
        // here rather than overflowing the plotting library's integer coordinates.
        for (col, field) in header.iter().zip(rec.iter()) {
            // Integers (seeds, counts) are labels, not drawn.
            if field.trim().parse::<i64>().is_ok() || field.trim().parse::<u64>().is_ok() {
                continue;
            }
            if let Ok(v) = field.trim().parse::<f64>() {
                if v.is_finite() && v.abs() > MAX_FIGURE_VALUE {
                    return Err(Error::input(format!(
                        "{}: row {}, column {col} = {}: expected at most {} in magnitude",
                        path.display(),
                        i + 1,
                        ivf_kinematics::show(v),
                        ivf_kinematics::show(MAX_FIGURE_VALUE)
                    )));
                }
            }
        }
        rows.push(rec.deserialize(Some(&header)).map_err(|e| malformed(&e))?);
    }
    Ok(rows)
}

/// Largest magnitude of a value drawn in a figure.
pub const MAX_FIGURE_VALUE: f64 = 1e9;

/// The `geometry` of an experiment manifest.
pub fn read_geometry(manifest: &Path) -> Result<Geometry, Error> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| Error::input(format!("cannot read {}: {e}", manifest.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: not JSON: {e}", manifest.display())))?;
    let g = v.get("geometry").ok_or_else(|| {
        Error::input(format!(
            "{}: no geometry (written by ivf experiment of this version; rerun it)",
            manifest.display()
        ))
    })?;
    serde_json::from_value(g.clone()).map_err(|e| {
        Error::input(format!(
            "{}: geometry is malformed: {e}",
            manifest.display()
        ))
    })
}
