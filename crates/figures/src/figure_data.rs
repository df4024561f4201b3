//! The data the figures are drawn from, as `ivf experiment` writes it and `ivf report` reads it
//! (through [`ivf_results::run::ExperimentFolder`]): per-trial beta profiles (`profiles.csv`),
//! sampled TCP paths (`paths.csv`) and the fixture geometry (in the manifest).

use ivf_results::Error;
use std::path::Path;

pub use ivf_results::rows::{Geometry, PathRow, ProfileRow};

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
