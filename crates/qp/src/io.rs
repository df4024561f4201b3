//! The JSON form of a QP (schema of `problems/README.md`): `P`, `q`, `A`, `l`, `u`, `lb`, `ub`,
//! row-major; a vector is `null` when every entry is unbounded, an entry is `null` when that
//! one is (JSON has no infinity).

use crate::problem::QpProblem;
use nalgebra::{SMatrix, SVector};
use serde::Serialize;
use serde_json::Value;

/// A QP in its JSON form: matrices as lists of rows, bounds as lists with `null` for an
/// unbounded entry, `null` for a vector with no bound at all.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QpJson {
    /// Cost Hessian.
    #[serde(rename = "P")]
    pub p: Vec<Vec<f64>>,
    /// Cost vector.
    pub q: Vec<f64>,
    /// Constraint matrix.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// Lower bounds of `A x`.
    pub l: Option<Vec<Option<f64>>>,
    /// Upper bounds of `A x`.
    pub u: Option<Vec<Option<f64>>>,
    /// Lower bounds of `x`.
    pub lb: Option<Vec<Option<f64>>>,
    /// Upper bounds of `x`.
    pub ub: Option<Vec<Option<f64>>>,
}

fn matrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

fn bounds<const R: usize>(v: &SVector<f64, R>) -> Option<Vec<Option<f64>>> {
    (!v.iter().all(|x| x.is_infinite()))
        .then(|| v.iter().map(|x| x.is_finite().then_some(*x)).collect())
}

impl QpJson {
    /// The JSON form of `p`.
    pub fn of<const N: usize, const M: usize>(p: &QpProblem<N, M>) -> Self {
        QpJson {
            p: matrix(&p.p),
            q: p.q.iter().copied().collect(),
            a: matrix(&p.a),
            l: bounds(&p.l),
            u: bounds(&p.u),
            lb: bounds(&p.lb),
            ub: bounds(&p.ub),
        }
    }
}

/// The problem as a JSON object.
pub fn to_json<const N: usize, const M: usize>(p: &QpProblem<N, M>) -> Value {
    serde_json::to_value(QpJson::of(p)).expect("a problem serialises")
}

/// A field of a problem file is missing or malformed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field {field}: {reason}")]
pub struct FieldError {
    /// Field name (e.g. `A[3]`).
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

fn err(field: impl Into<String>, reason: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        reason: reason.into(),
    }
}

fn vector<const R: usize>(
    v: &Value,
    field: &str,
    unbounded: f64,
) -> Result<SVector<f64, R>, FieldError> {
    if v.is_null() {
        if unbounded == 0.0 {
            return Err(err(field, "is null, expected a vector"));
        }
        return Ok(SVector::from_element(unbounded));
    }
    let a = v
        .as_array()
        .ok_or_else(|| err(field, format!("expected an array of {R} numbers")))?;
    if a.len() != R {
        return Err(err(field, format!("has {} entries, expected {R}", a.len())));
    }
    let mut out = SVector::zeros();
    for (i, x) in a.iter().enumerate() {
        out[i] = match x {
            Value::Null if unbounded != 0.0 => unbounded,
            _ => x
                .as_f64()
                .ok_or_else(|| err(format!("{field}[{i}]"), format!("{x} is not a number")))?,
        };
    }
    Ok(out)
}

fn matrix_from<const R: usize, const C: usize>(
    v: &Value,
    field: &str,
) -> Result<SMatrix<f64, R, C>, FieldError> {
    let rows = v
        .as_array()
        .ok_or_else(|| err(field, format!("expected {R} rows of {C} numbers")))?;
    if rows.len() != R {
        return Err(err(field, format!("has {} rows, expected {R}", rows.len())));
    }
    let mut m = SMatrix::<f64, R, C>::zeros();
    for (i, r) in rows.iter().enumerate() {
        let row = vector::<C>(r, &format!("{field}[{i}]"), 0.0)?;
        m.set_row(i, &row.transpose());
    }
    Ok(m)
}

/// Read a problem from its JSON object; errors name the field.
pub fn from_json<const N: usize, const M: usize>(v: &Value) -> Result<QpProblem<N, M>, FieldError> {
    let get = |k: &str| v.get(k).ok_or_else(|| err(k, "is missing"));
    Ok(QpProblem {
        p: matrix_from(get("P")?, "P")?,
        q: vector(get("q")?, "q", 0.0)?,
        a: matrix_from(get("A")?, "A")?,
        l: vector(get("l")?, "l", f64::NEG_INFINITY)?,
        u: vector(get("u")?, "u", f64::INFINITY)?,
        lb: vector(get("lb")?, "lb", f64::NEG_INFINITY)?,
        ub: vector(get("ub")?, "ub", f64::INFINITY)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};
    use serde_json::json;

    #[test]
    fn round_trip_and_errors() {
        let mut p = QpProblem::new(
            Matrix2::new(2.0, 0.5, 0.5, 1.0),
            Vector2::new(1.0, -1.0),
            Matrix2::identity(),
            Vector2::new(-1.0, f64::NEG_INFINITY),
            Vector2::new(1.0, 2.0),
        );
        p.ub = Vector2::new(3.0, f64::INFINITY);
        let v = to_json(&p);
        assert!(v["lb"].is_null() && v["ub"][1].is_null());
        assert_eq!(from_json::<2, 2>(&v).unwrap(), p);
        let mut bad = v.clone();
        bad["A"][1] = json!([1.0]);
        assert_eq!(from_json::<2, 2>(&bad).unwrap_err().field, "A[1]");
        let mut bad = v.clone();
        bad.as_object_mut().unwrap().remove("q");
        assert!(from_json::<2, 2>(&bad)
            .unwrap_err()
            .to_string()
            .contains("q"));
        let mut bad = v;
        bad["P"][0][1] = json!("x");
        assert_eq!(from_json::<2, 2>(&bad).unwrap_err().field, "P[0][1]");
    }
}
