//! `ivf._ivf`: the workbench's dense Goldfarb-Idnani QP solver for Python, and the control
//! step ([`controller`]).
//!
//! The solver is compiled for fixed sizes (`N` variables, `M` two-sided rows). A problem is
//! served by the smallest compiled capacity that holds it, padded exactly: each extra variable
//! gets `P_ii = 1`, `q_i = 0` and no bounds or rows (its optimum is 0 and it couples to
//! nothing), each extra row is `-inf <= 0 x <= inf` (never active). A problem beyond the
//! largest capacity is refused with the capacities in the message. The arguments are qpsolvers'
//! (`G x <= h`, `A x = b`, `lb <= x <= ub`), checked here in one pass; the Python layer
//! (`ivf/__init__.py`) only converts them to float64 arrays and builds qpsolvers' objects.

mod controller;

use ivf_qp::{GoldfarbIdnani, GoldfarbIdnaniSettings, QpProblem, QpSolver, QpStatus};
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

type View1<'a> = numpy::ndarray::ArrayView1<'a, f64>;
type View2<'a> = numpy::ndarray::ArrayView2<'a, f64>;

/// One problem in qpsolvers' form, as borrowed arrays (checked).
struct Parts<'a> {
    p: View2<'a>,
    q: View1<'a>,
    g: Option<(View2<'a>, View1<'a>)>,
    a: Option<(View2<'a>, View1<'a>)>,
    lb: Option<View1<'a>>,
    ub: Option<View1<'a>>,
}

impl Parts<'_> {
    fn n(&self) -> usize {
        self.q.len()
    }
    fn m_ineq(&self) -> usize {
        self.g.as_ref().map_or(0, |(g, _)| g.nrows())
    }
    fn m(&self) -> usize {
        self.m_ineq() + self.a.as_ref().map_or(0, |(a, _)| a.nrows())
    }
}

/// What a solve returns to Python: status, x, row multipliers, bound multipliers, iterations,
/// the solver's own time (s).
type Answer = (String, Vec<f64>, Vec<f64>, Vec<f64>, u32, f64);

fn solve_at<const N: usize, const M: usize>(r: &Parts, settings: GoldfarbIdnaniSettings) -> Answer {
    let (n, m, mi) = (r.n(), r.m(), r.m_ineq());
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
    }
    if let Some(lb) = &r.lb {
        (0..n).for_each(|i| p.lb[i] = lb[i]);
    }
    if let Some(ub) = &r.ub {
        (0..n).for_each(|i| p.ub[i] = ub[i]);
    }
    if let Some((g, h)) = &r.g {
        for k in 0..mi {
            (0..n).for_each(|j| p.a[(k, j)] = g[(k, j)]);
            p.u[k] = h[k];
        }
    }
    if let Some((a, b)) = &r.a {
        for k in 0..m - mi {
            (0..n).for_each(|j| p.a[(mi + k, j)] = a[(k, j)]);
            p.l[mi + k] = b[k];
            p.u[mi + k] = b[k];
        }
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

fn dispatch(r: &Parts, settings: GoldfarbIdnaniSettings) -> Option<Answer> {
    let (n, m) = (r.n(), r.m());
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

/// A shape as NumPy prints it.
fn shape_text(s: &[usize]) -> String {
    match s {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A value as NumPy prints it.
fn value_text(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        v.to_string()
    }
}

fn check_shape(name: &str, got: &[usize], want: &[usize], shown: &str) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name} has shape {}; expected {shown}",
            shape_text(got)
        )))
    }
}

/// Every entry finite (`bound`: infinite allowed, NaN not), else an error naming the first.
fn check_finite<D: numpy::ndarray::Dimension>(
    name: &str,
    a: &numpy::ndarray::ArrayView<'_, f64, D>,
    bound: bool,
) -> PyResult<()> {
    let shape = a.shape().to_vec();
    // `iter` runs in logical (row-major) order, whatever the strides.
    for (k, v) in a.iter().enumerate() {
        if v.is_nan() || (!bound && v.is_infinite()) {
            let idx: Vec<String> = match shape[..] {
                [_, cols] => vec![(k / cols).to_string(), (k % cols).to_string()],
                _ => vec![k.to_string()],
            };
            return Err(PyValueError::new_err(format!(
                "{name}[{}] = {}: expected a finite number{}",
                idx.join(", "),
                value_text(*v),
                if bound { " (or an infinite bound)" } else { "" }
            )));
        }
    }
    Ok(())
}

/// A pair `(G, h)` or `(A, b)`: both or neither, shapes `(rows, n)` and `(rows,)`.
fn pair<'a>(
    names: (&str, &str),
    m: Option<&'a PyReadonlyArray2<'_, f64>>,
    v: Option<&'a PyReadonlyArray1<'_, f64>>,
    n: usize,
    bound: bool,
) -> PyResult<Option<(View2<'a>, View1<'a>)>> {
    match (m, v) {
        (None, None) => Ok(None),
        (Some(m), Some(v)) => {
            let (m, v) = (m.as_array(), v.as_array());
            check_shape(names.0, m.shape(), &[m.nrows(), n], &format!("(rows, {n})"))?;
            check_shape(names.1, v.shape(), &[m.nrows()], &shape_text(&[m.nrows()]))?;
            check_finite(names.0, &m, false)?;
            check_finite(names.1, &v, bound)?;
            Ok(Some((m, v)))
        }
        _ => Err(PyValueError::new_err(format!(
            "{} and {} go together: pass both or neither",
            names.0, names.1
        ))),
    }
}

/// Solve `min 1/2 x'Px + q'x  s.t.  G x <= h,  A x = b,  lb <= x <= ub` (qpsolvers' form;
/// float64 arrays, any strides; `+inf` in `h` or `ub` and `-inf` in `lb` are no bounds, while
/// `-inf` in `h` or `ub`, `+inf` in `lb` or an infinite `b` are bounds no `x` meets: primal
/// infeasible, no solve) with our
/// Goldfarb-Idnani solver, cold. Returns `(status, x, y, z, iterations, solve_time_s)`: `y` the
/// multipliers of the rows `G` then `A`, `z` of the bounds (positive on an active upper bound,
/// as qpsolvers), `solve_time_s` the solver's own timer. Shapes and values are checked, the
/// errors naming the argument.
#[pyfunction]
#[pyo3(signature = (p, q, g=None, h=None, a=None, b=None, lb=None, ub=None, max_iter=200, primal_tol=1e-12))]
#[allow(clippy::too_many_arguments)]
fn solve_qp(
    p: PyReadonlyArray2<'_, f64>,
    q: PyReadonlyArray1<'_, f64>,
    g: Option<PyReadonlyArray2<'_, f64>>,
    h: Option<PyReadonlyArray1<'_, f64>>,
    a: Option<PyReadonlyArray2<'_, f64>>,
    b: Option<PyReadonlyArray1<'_, f64>>,
    lb: Option<PyReadonlyArray1<'_, f64>>,
    ub: Option<PyReadonlyArray1<'_, f64>>,
    max_iter: u32,
    primal_tol: f64,
) -> PyResult<Answer> {
    let (pv, qv) = (p.as_array(), q.as_array());
    if pv.nrows() != pv.ncols() {
        return Err(PyValueError::new_err(format!(
            "P has shape {}; expected a square matrix (n, n)",
            shape_text(pv.shape())
        )));
    }
    let n = pv.nrows();
    check_shape("q", qv.shape(), &[n], &shape_text(&[n]))?;
    check_finite("P", &pv, false)?;
    check_finite("q", &qv, false)?;
    let bound = |name: &str, v: &Option<PyReadonlyArray1<'_, f64>>| -> PyResult<()> {
        if let Some(v) = v {
            let v = v.as_array();
            check_shape(name, v.shape(), &[n], &shape_text(&[n]))?;
            check_finite(name, &v, true)?;
        }
        Ok(())
    };
    bound("lb", &lb)?;
    bound("ub", &ub)?;
    let parts = Parts {
        p: pv,
        q: qv,
        g: pair(("G", "h"), g.as_ref(), h.as_ref(), n, true)?,
        a: pair(("A", "b"), a.as_ref(), b.as_ref(), n, true)?,
        lb: lb.as_ref().map(|v| v.as_array()),
        ub: ub.as_ref().map(|v| v.as_array()),
    };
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
    let m = parts.m();
    // A bound no x can meet: `h_i = -inf`, `ub_i = -inf`, `lb_i = +inf`, an infinite `b_i`.
    let any =
        |v: Option<View1<'_>>, bad: fn(f64) -> bool| v.is_some_and(|v| v.iter().any(|&x| bad(x)));
    let unmeetable = any(parts.g.as_ref().map(|(_, h)| h.view()), |x| {
        x == f64::NEG_INFINITY
    }) || any(parts.ub.as_ref().map(|u| u.view()), |x| {
        x == f64::NEG_INFINITY
    }) || any(parts.lb.as_ref().map(|l| l.view()), |x| x == f64::INFINITY)
        || any(parts.a.as_ref().map(|(_, b)| b.view()), f64::is_infinite);
    if unmeetable {
        return Ok((
            QpStatus::PrimalInfeasible.name().to_string(),
            vec![0.0; n],
            vec![0.0; m],
            vec![0.0; n],
            0,
            0.0,
        ));
    }
    let answer = dispatch(&parts, settings).ok_or_else(|| {
        let shown: Vec<String> = CAPACITIES
            .iter()
            .map(|(cn, cm)| format!("{cn} x {cm}"))
            .collect();
        PyValueError::new_err(format!(
            "{n} variables and {m} constraint rows (inequalities plus equalities): beyond the solver's compiled capacities (variables x rows: {})",
            shown.join(", ")
        ))
    })?;
    // No non-finite answer leaves: a solution that is not finite is a numerical failure.
    let finite = answer
        .1
        .iter()
        .chain(&answer.2)
        .chain(&answer.3)
        .all(|v| v.is_finite());
    if !finite {
        let (_, _, _, _, iterations, time) = answer;
        return Ok((
            QpStatus::NumericalError.name().to_string(),
            vec![0.0; n],
            vec![0.0; m],
            vec![0.0; n],
            iterations,
            time,
        ));
    }
    Ok(answer)
}

/// The compiled capacities `(variables, rows)`, smallest first.
#[pyfunction]
fn capacities() -> Vec<(usize, usize)> {
    CAPACITIES.to_vec()
}

/// The extension module.
#[pymodule]
fn _ivf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_qp, m)?)?;
    m.add_function(wrap_pyfunction!(capacities, m)?)?;
    controller::register(m)?;
    Ok(())
}
