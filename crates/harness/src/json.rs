//! Matrices as JSON: a vector as a list, a matrix as a list of rows.

use serde_json::{json, Value};

/// A vector as a JSON list, a matrix as a list of rows.
pub fn mat_json<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Value {
    if m.ncols() == 1 {
        json!(m.iter().copied().collect::<Vec<f64>>())
    } else {
        json!((0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>())
    }
}
