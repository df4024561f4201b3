//! The control step from Python: `Controller(start, target, ...)` owns an `ivf_control`
//! controller and its preallocated workspace; `.step(q, force, torque)` reads the NumPy inputs
//! in place and returns `qdot` with the diagnostics of `ivf step --json`. `fk(q)` gives the
//! pose and the geometric Jacobian. Errors raise one exception type per kind.

use ivf_control::{Backend, ControlSettings, SvfMode};
use ivf_guidance::{Guidance, GuidanceParams, Target};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

create_exception!(
    _ivf,
    RobotError,
    PyValueError,
    "The robot file or chain cannot be loaded."
);
create_exception!(
    _ivf,
    SettingsError,
    PyValueError,
    "A control or guidance setting is invalid."
);
create_exception!(
    _ivf,
    UnavailableError,
    PyValueError,
    "This build lacks the back-end."
);
create_exception!(
    _ivf,
    GuidanceError,
    PyValueError,
    "The fixture (start, target, parameters) is invalid."
);
create_exception!(
    _ivf,
    StepError,
    PyValueError,
    "A control step input is not finite or out of range."
);

fn robot(
    path: Option<std::path::PathBuf>,
    base: Option<String>,
    tip: Option<String>,
) -> PyResult<Robot7> {
    match path {
        None if base.is_some() || tip.is_some() => Err(RobotError::new_err(
            "base and tip name links of a URDF: pass robot=PATH with them",
        )),
        None => Ok(ivf_kinematics::kuka_lbr_med7_r800()),
        Some(p) => Robot7::from_path(&p, &ivf_kinematics::UrdfChain { base, tip })
            .map_err(|e| RobotError::new_err(format!("robot {}: {e}", p.display()))),
    }
}

fn array<const N: usize>(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<[f64; N]> {
    let v = a.as_array();
    if v.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} has shape ({},); expected ({N},)",
            v.len()
        )));
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// One control period of the I-VF pipeline for a fixture from `start` (m, base frame) to
/// `target` (`[x, y, z, rx, ry, rz]`: position and rotation vector), on the KUKA LBR Med 7 R800
/// or the 7-joint chain of a URDF.
#[pyclass(unsendable, module = "ivf._ivf")]
pub struct Controller {
    c: ivf_control::Controller,
    ws: ivf_control::Workspace,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (start, target, robot=None, base=None, tip=None, scheme="ivf", backend="qp-goldfarb-idnani", settings=None, params=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        start: [f64; 3],
        target: [f64; 6],
        robot: Option<std::path::PathBuf>,
        base: Option<String>,
        tip: Option<String>,
        scheme: &str,
        backend: &str,
        settings: Option<&str>,
        params: Option<&str>,
    ) -> PyResult<Self> {
        let robot = self::robot(robot, base, tip)?;
        let scheme: ivf_control::Scheme = scheme.parse().map_err(|_| {
            SettingsError::new_err(format!(
                "scheme = {scheme:?}: expected one of ivf, svf, vf, adm, ivf-nobeta"
            ))
        })?;
        let backend: Backend = backend
            .parse()
            .map_err(|e| SettingsError::new_err(format!("backend: {e}")))?;
        if !backend.available() {
            return Err(UnavailableError::new_err(format!(
                "backend {backend}: not in this build"
            )));
        }
        let settings = match settings {
            Some(t) => ControlSettings::from_toml_str(t)
                .map_err(|e| SettingsError::new_err(format!("settings: {e}")))?,
            None => ControlSettings::default(),
        };
        let params = match params {
            Some(t) => GuidanceParams::from_toml_str(t)
                .map_err(|e| SettingsError::new_err(format!("params: {e}")))?,
            None => GuidanceParams::default(),
        };
        let target = Target::from_rotation_vector(
            Vector3::new(target[0], target[1], target[2]),
            Vector3::new(target[3], target[4], target[5]),
        );
        let guidance = Guidance::new(params, &Vector3::from(start), target)
            .map_err(|e| GuidanceError::new_err(format!("the fixture of start and target: {e}")))?;
        let c = ivf_control::Controller::new(&robot, guidance, scheme, backend, settings).map_err(
            |e| match e {
                ivf_control::ControlError::Settings(e) => SettingsError::new_err(e.to_string()),
                ivf_control::ControlError::Unavailable(e) => {
                    UnavailableError::new_err(e.to_string())
                }
                ivf_control::ControlError::Guidance(e) => GuidanceError::new_err(e.to_string()),
            },
        )?;
        let ws = c.workspace();
        Ok(Self { c, ws })
    }

    /// One step at joint positions `q` (7, rad) under the sensed `force` (3, N) and `torque`
    /// (3, N m), base frame: `(qdot, diagnostics)`, the diagnostics as `ivf step --json`'s.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        force: PyReadonlyArray1<'py, f64>,
        torque: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let q = Q7::from(array::<7>("q", &q)?);
        let f = Vector3::from(array::<3>("force", &force)?);
        let t = Vector3::from(array::<3>("torque", &torque)?);
        let o = self
            .c
            .step(&mut self.ws, &q, &f, &t, SvfMode::Translate)
            .map_err(|e| StepError::new_err(e.to_string()))?;
        let d = &o.diagnostics;
        let dict = PyDict::new(py);
        dict.set_item("beta_before_deg", d.beta_before.map(f64::to_degrees))?;
        dict.set_item("beta_term", d.beta_term.name())?;
        dict.set_item("status", d.status.name())?;
        dict.set_item("iterations", d.iterations)?;
        dict.set_item("solve_time_us", d.solve_time.as_secs_f64() * 1e6)?;
        dict.set_item("equality_residual", d.equality_residual)?;
        dict.set_item("bound_margin", d.bound_margin)?;
        dict.set_item("mu", d.mu)?;
        dict.set_item("convexified", d.convexification.clipped)?;
        dict.set_item("min_eigenvalue", d.convexification.min_eigenvalue)?;
        dict.set_item("pinv_lambda_sq", d.pinv_lambda_sq)?;
        dict.set_item("velocity_scale", d.velocity_scale)?;
        Ok((PyArray1::from_slice(py, o.qdot.as_slice()), dict))
    }
}

/// A NumPy matrix handed to Python.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;

/// The TCP pose (4 x 4 homogeneous) and the geometric Jacobian (6 x 7: linear rows, then
/// angular, base frame) at `q`.
#[pyfunction]
#[pyo3(signature = (q, robot=None, base=None, tip=None))]
pub fn fk<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    robot: Option<std::path::PathBuf>,
    base: Option<String>,
    tip: Option<String>,
) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
    let robot = self::robot(robot, base, tip)?;
    let q = array::<7>("q", &q)?;
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "q[{i}] = {}: expected a finite number",
            q[i]
        )));
    }
    let mut kin = KinematicsData::new(&robot);
    robot.fk_jacobian(&Q7::from(q), &mut kin);
    let (r, p) = (kin.tcp.rotation, kin.tcp.translation);
    let pose: Vec<Vec<f64>> = (0..4)
        .map(|i| {
            if i < 3 {
                vec![r[(i, 0)], r[(i, 1)], r[(i, 2)], p[i]]
            } else {
                vec![0.0, 0.0, 0.0, 1.0]
            }
        })
        .collect();
    let jac: Vec<Vec<f64>> = (0..6)
        .map(|i| (0..7).map(|j| kin.jacobian[(i, j)]).collect())
        .collect();
    Ok((
        PyArray2::from_vec2(py, &pose)?,
        PyArray2::from_vec2(py, &jac)?,
    ))
}

/// Register the controller, `fk` and the exception types.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    let py = m.py();
    m.add("RobotError", py.get_type::<RobotError>())?;
    m.add("SettingsError", py.get_type::<SettingsError>())?;
    m.add("UnavailableError", py.get_type::<UnavailableError>())?;
    m.add("GuidanceError", py.get_type::<GuidanceError>())?;
    m.add("StepError", py.get_type::<StepError>())?;
    Ok(())
}
