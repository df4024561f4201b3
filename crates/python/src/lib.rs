//! `ivf._ivf`: the workbench's dense Goldfarb-Idnani QP solver for Python, and the control
//! step ([`controller`]).
//!
//! The solver is compiled for fixed sizes (`N` variables, `M` two-sided rows). A problem is
//! served by the smallest compiled capacity that holds it, padded exactly: each extra variable
//! gets `P_ii = 1`, `q_i = 0` and no bounds or rows (its optimum is 0 and it couples to
//! nothing), each extra row is `-inf <= 0 x <= inf` (never active). A problem beyond the
//! largest capacity is refused with the capacity in the message. The argument conventions of
//! qpsolvers live in the Python layer (`ivf/__init__.py`), which stacks `G x <= h` and
//! `A x = b` into the rows `l <= A x <= u`.

mod controller;

use ivf_qp::{GoldfarbIdnani, GoldfarbIdnaniSettings, QpProblem, QpSolver};
use nalgebra::{SMatrix, SVector};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The compiled capacities `(N, M)`, smallest first: our control problem's exact size, then
/// larger ones (the active-set mask holds `N + M <= 64` candidates).
const CAPACITIES: [(usize, usize); 7] = [
    (7, 6),
    (8, 8),
    (16, 16),
    (16, 32),
    (16, 48),
    (24, 40),
    (32, 32),
];

/// One problem in the rows form, as borrowed arrays.
struct Rows<'a> {
    p: numpy::ndarray::ArrayView2<'a, f64>,
    q: numpy::ndarray::ArrayView1<'a, f64>,
    a: numpy::ndarray::ArrayView2<'a, f64>,
    l: numpy::ndarray::ArrayView1<'a, f64>,
    u: numpy::ndarray::ArrayView1<'a, f64>,
    lb: numpy::ndarray::ArrayView1<'a, f64>,
    ub: numpy::ndarray::ArrayView1<'a, f64>,
}

/// What a solve returns to Python.
type Answer = (String, Vec<f64>, Vec<f64>, Vec<f64>, u32, f64);

fn solve_at<const N: usize, const M: usize>(r: &Rows, settings: GoldfarbIdnaniSettings) -> Answer {
    let (n, m) = (r.q.len(), r.l.len());
    let mut p = Box::new(QpProblem::<N, M>::new(
        SMatrix::identity(),
        SVector::zeros(),
        SMatrix::zeros(),
        SVector::from_element(f64::NEG_INFINITY),
        SVector::from_element(f64::INFINITY),
    ));
    for i in 0..n {
        for j in 0..n {
            p.p[(i, j)] = r.p[(i, j)];
        }
        p.q[i] = r.q[i];
        p.lb[i] = r.lb[i];
        p.ub[i] = r.ub[i];
    }
    for k in 0..m {
        for j in 0..n {
            p.a[(k, j)] = r.a[(k, j)];
        }
        p.l[k] = r.l[k];
        p.u[k] = r.u[k];
    }
    let mut solver = Box::new(GoldfarbIdnani::<N, M>::new(settings));
    let s = solver.solve(&p);
    (
        s.status.name().to_string(),
        s.x.as_slice()[..n].to_vec(),
        s.y.as_slice()[..m].to_vec(),
        s.z.as_slice()[..n].to_vec(),
        s.iterations,
        s.solve_time.as_secs_f64(),
    )
}

fn dispatch(r: &Rows, settings: GoldfarbIdnaniSettings) -> Option<Answer> {
    let (n, m) = (r.q.len(), r.l.len());
    let k = CAPACITIES.iter().position(|&(cn, cm)| n <= cn && m <= cm)?;
    Some(match k {
        0 => solve_at::<7, 6>(r, settings),
        1 => solve_at::<8, 8>(r, settings),
        2 => solve_at::<16, 16>(r, settings),
        3 => solve_at::<16, 32>(r, settings),
        4 => solve_at::<16, 48>(r, settings),
        5 => solve_at::<24, 40>(r, settings),
        _ => solve_at::<32, 32>(r, settings),
    })
}

/// Solve `min 1/2 x'Px + q'x  s.t.  l <= A x <= u,  lb <= x <= ub` (float64 arrays; infinite
/// bounds are no bounds) with our Goldfarb-Idnani solver, cold. Returns `(status, x, y, z,
/// iterations, solve_time_s)`: `y` the row multipliers and `z` the bound multipliers (OSQP's
/// sign convention: positive on an active upper bound), `solve_time_s` the solver's own timer.
#[pyfunction]
#[pyo3(signature = (p, q, a, l, u, lb, ub, max_iter=200, primal_tol=1e-12))]
#[allow(clippy::too_many_arguments)]
fn solve(
    p: PyReadonlyArray2<'_, f64>,
    q: PyReadonlyArray1<'_, f64>,
    a: PyReadonlyArray2<'_, f64>,
    l: PyReadonlyArray1<'_, f64>,
    u: PyReadonlyArray1<'_, f64>,
    lb: PyReadonlyArray1<'_, f64>,
    ub: PyReadonlyArray1<'_, f64>,
    max_iter: u32,
    primal_tol: f64,
) -> PyResult<Answer> {
    let r = Rows {
        p: p.as_array(),
        q: q.as_array(),
        a: a.as_array(),
        l: l.as_array(),
        u: u.as_array(),
        lb: lb.as_array(),
        ub: ub.as_array(),
    };
    let (n, m) = (r.q.len(), r.l.len());
    let shape = |name: &str, got: &[usize], want: &[usize]| {
        if got == want {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "{name} has shape {got:?}; expected {want:?}"
            )))
        }
    };
    shape("P", r.p.shape(), &[n, n])?;
    shape("A", r.a.shape(), &[m, n])?;
    shape("u", r.u.shape(), &[m])?;
    shape("lb", r.lb.shape(), &[n])?;
    shape("ub", r.ub.shape(), &[n])?;
    if !(primal_tol.is_finite() && primal_tol > 0.0) {
        return Err(PyValueError::new_err(format!(
            "primal_tol = {primal_tol}: expected a finite number > 0"
        )));
    }
    let settings = GoldfarbIdnaniSettings {
        max_iter,
        primal_tol,
        warm_start: false,
        measure_time: true,
        ..GoldfarbIdnaniSettings::default()
    };
    dispatch(&r, settings).ok_or_else(|| {
        let shown: Vec<String> = CAPACITIES
            .iter()
            .map(|(cn, cm)| format!("{cn} x {cm}"))
            .collect();
        PyValueError::new_err(format!(
            "{n} variables and {m} constraint rows (inequalities plus equalities): beyond the solver's compiled capacities (variables x rows: {})",
            shown.join(", ")
        ))
    })
}

/// The compiled capacities `(variables, rows)`, smallest first.
#[pyfunction]
fn capacities() -> Vec<(usize, usize)> {
    CAPACITIES.to_vec()
}

/// The extension module.
#[pymodule]
fn _ivf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(capacities, m)?)?;
    controller::register(m)?;
    Ok(())
}
