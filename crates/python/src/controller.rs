//! The control step from Python: `Controller(start, target, ...)` (or
//! `Controller.from_experiment(...)`, the fixture, arm and settings of an experiment file) owns
//! an `ivf_control` controller and its preallocated workspace; `.step(q, force, torque)` reads
//! the NumPy inputs in place and returns `qdot` with the diagnostics of `ivf step --json`.
//! `fk(q)` gives the pose and the geometric Jacobian. Errors raise one exception type per kind.

use ivf_control::ReportValue;
use ivf_control::{Backend, ControlSettings, SvfMode};
use ivf_guidance::options::OptionEnum;
use ivf_guidance::{GuidanceParams, Target};
use ivf_kinematics::{so3, KinematicsData, Robot7, Q7};
use ivf_sim::experiment::Experiment;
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

/// A vector of `N` numbers from any array-like (a float64 array as it is; lists, tuples,
/// integer arrays and `(N, 1)` or `(1, N)` columns through `numpy.asarray(x, dtype=float)`);
/// complex input and other shapes are refused naming the argument and the expected shape.
fn array<const N: usize>(name: &str, x: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    // The fast path: a float64 vector, as the control loop passes it.
    if let Ok(a) = x.extract::<PyReadonlyArray1<'_, f64>>() {
        let v = a.as_array();
        if v.len() == N {
            return Ok(std::array::from_fn(|i| v[i]));
        }
    }
    let np = x.py().import("numpy")?;
    if np.call_method1("iscomplexobj", (x,))?.is_truthy()? {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{name} is complex; expected {N} real numbers"
        )));
    }
    let kwargs = PyDict::new(x.py());
    kwargs.set_item("dtype", "float64")?;
    let a = np
        .call_method("asarray", (x,), Some(&kwargs))
        .map_err(|e| PyValueError::new_err(format!("{name}: not {N} numbers ({e})")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    let fits = match shape[..] {
        [n] => n == N,
        [r, c] => (r == N && c == 1) || (r == 1 && c == N),
        _ => false,
    };
    if !fits {
        let shown: Vec<String> = shape.iter().map(usize::to_string).collect();
        return Err(PyValueError::new_err(format!(
            "{name} has shape ({}{}); expected ({N},) (or a ({N}, 1) column)",
            shown.join(", "),
            if shape.len() == 1 { "," } else { "" }
        )));
    }
    let flat = a.call_method1("reshape", (N,))?;
    let v: Vec<f64> = flat.call_method0("tolist")?.extract()?;
    Ok(std::array::from_fn(|i| v[i]))
}

/// Most steps [`Controller::time_steps`] takes in one call.
const MAX_TIMED_STEPS: usize = 10_000_000;

/// `q` within the arm's joint limits, unless `allow` (as `ivf step --allow-outside-limits`).
fn check_limits(robot: &Robot7, q: &Q7, allow: bool) -> PyResult<()> {
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(StepError::new_err(format!(
            "q[{i}] = {}: expected a finite number",
            q[i]
        )));
    }
    if allow {
        return Ok(());
    }
    robot.check_limits(q).map_err(|e| {
        StepError::new_err(format!(
            "q: {e}; pass allow_outside_limits=True to evaluate it anyway"
        ))
    })
}

/// One control period of a guidance scheme (I-VF, S-VF, VF, Adm, I-VF without its beta term)
/// for a fixture from `start` (m, base frame) to `target` (`[x, y, z, rx, ry, rz]`: position
/// and rotation vector), on the KUKA LBR Med 7 R800 or the 7-joint chain of a URDF.
#[pyclass(unsendable, module = "ivf._ivf")]
pub struct Controller {
    c: ivf_control::Controller,
    ws: ivf_control::Workspace,
    /// The fixture's start `p_i` (the cone keeps only its axis).
    start: [f64; 3],
    /// The experiment's start configuration, when built from one.
    q0: Option<[f64; 7]>,
}

/// `text` as an option of kind `T` (a scheme, S-VF's mode), or an error naming the value and
/// the options.
fn option<T: OptionEnum>(what: &str, text: &str) -> PyResult<T> {
    text.parse().map_err(|_| {
        let names: Vec<&str> = T::VARIANTS.iter().map(|v| v.option_name()).collect();
        SettingsError::new_err(format!(
            "{what} = {text:?}: expected one of {}",
            names.join(", ")
        ))
    })
}

/// The step's inputs: `q` (7), `force` (3), `torque` (3), their shapes checked.
fn step_inputs(
    q: &Bound<'_, PyAny>,
    force: &Bound<'_, PyAny>,
    torque: &Bound<'_, PyAny>,
) -> PyResult<(Q7, Vector3<f64>, Vector3<f64>)> {
    Ok((
        Q7::from(array::<7>("q", q)?),
        Vector3::from(array::<3>("force", force)?),
        Vector3::from(array::<3>("torque", torque)?),
    ))
}

fn backend_of(backend: &str) -> PyResult<Backend> {
    let b: Backend = backend
        .parse()
        .map_err(|e| SettingsError::new_err(format!("backend: {e}")))?;
    if !b.available() {
        return Err(UnavailableError::new_err(format!(
            "backend {b}: not in this build"
        )));
    }
    Ok(b)
}

fn control_error(e: ivf_control::ControlError) -> PyErr {
    match e {
        ivf_control::ControlError::Settings(e) => SettingsError::new_err(e.to_string()),
        ivf_control::ControlError::Unavailable(e) => UnavailableError::new_err(e.to_string()),
        ivf_control::ControlError::Guidance(e) => {
            GuidanceError::new_err(format!("the fixture of start and target: {e}"))
        }
    }
}

impl Controller {
    #[allow(clippy::too_many_arguments)]
    fn build(
        robot: &Robot7,
        params: GuidanceParams,
        start: [f64; 3],
        target: Target,
        scheme: ivf_control::Scheme,
        backend: Backend,
        settings: ControlSettings,
        q0: Option<[f64; 7]>,
    ) -> PyResult<Self> {
        let c = ivf_control::Controller::for_fixture(
            robot,
            params,
            &Vector3::from(start),
            target,
            scheme,
            backend,
            settings,
        )
        .map_err(control_error)?;
        let ws = c.workspace();
        Ok(Self { c, ws, start, q0 })
    }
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
        let (scheme, backend) = (option("scheme", scheme)?, backend_of(backend)?);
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
        Self::build(
            &robot, params, start, target, scheme, backend, settings, None,
        )
    }

    /// The fixture, arm and control settings of an experiment (`"exp1"`, `"exp2"` or a file):
    /// start at the TCP position of its `q0`, its target pose, its `[guidance]`, `[ik]`,
    /// `[safety]`, `[beta]`, `[loop]` and `[solver]` tables; `scheme` one of its schemes or any.
    #[staticmethod]
    #[pyo3(signature = (experiment, scheme="ivf", backend="qp-goldfarb-idnani"))]
    fn from_experiment(experiment: &str, scheme: &str, backend: &str) -> PyResult<Self> {
        let (scheme, backend) = (option("scheme", scheme)?, backend_of(backend)?);
        let (e, robot) = Experiment::load_with_robot(experiment)
            .map_err(|e| SettingsError::new_err(e.to_string()))?;
        let start = ivf_control::start_pose(&robot, &e.q0()).translation;
        Self::build(
            &robot,
            e.guidance.clone(),
            start.into(),
            e.target_pose(&robot),
            scheme,
            backend,
            e.control(),
            Some(e.q0),
        )
    }

    /// The fixture's start position p_i (m, base frame).
    #[getter]
    fn start(&self) -> [f64; 3] {
        self.start
    }

    /// The target pose as `[x, y, z, rx, ry, rz]` (position, rotation vector; base frame).
    #[getter]
    fn target(&self) -> [f64; 6] {
        let t = &self.c.guidance().fixture.target;
        let (p, r) = (t.position, so3::log(&t.rotation));
        [p.x, p.y, p.z, r.x, r.y, r.z]
    }

    /// The experiment's start configuration (7, rad), or None when not built from one.
    #[getter]
    fn q0(&self) -> Option<[f64; 7]> {
        self.q0
    }

    /// One step at joint positions `q` (7, rad) under the sensed `force` (3, N) and `torque`
    /// (3, N m), base frame: `(qdot, diagnostics)`, the diagnostics as `ivf step --json`'s.
    /// `mode` is S-VF's switch, `"translate"` or `"rotate"` (the other schemes ignore it).
    /// `q` outside the arm's joint limits is refused unless `allow_outside_limits`.
    #[pyo3(signature = (q, force, torque, mode="translate", allow_outside_limits=false))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        force: &Bound<'py, PyAny>,
        torque: &Bound<'py, PyAny>,
        mode: &str,
        allow_outside_limits: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let mode: SvfMode = option("mode", mode)?;
        let (q, f, t) = step_inputs(q, force, torque)?;
        check_limits(self.c.robot(), &q, allow_outside_limits)?;
        let o = self
            .c
            .step(&mut self.ws, &q, &f, &t, mode)
            .map_err(|e| StepError::new_err(e.to_string()))?;
        let dict = PyDict::new(py);
        // The same entries as `ivf step --json`'s diagnostics; undefined numbers stay NaN here.
        for (name, value) in ivf_control::StepReport::of(&o.diagnostics).entries() {
            match value {
                ReportValue::Number(x) => dict.set_item(name, x)?,
                ReportValue::Count(n) => dict.set_item(name, n)?,
                ReportValue::Flag(b) => dict.set_item(name, b)?,
                ReportValue::Text(t) => dict.set_item(name, t)?,
                ReportValue::Missing => dict.set_item(name, py.None())?,
            }
        }
        Ok((PyArray1::from_slice(py, o.qdot.as_slice()), dict))
    }

    /// The wall time (s) of `n` steps inside Rust at one state, with no Python call between
    /// them: the reference against which a `step` call from Python shows its overhead. `n` is
    /// 1 to 10,000,000; Ctrl-C interrupts it (signals are checked every 1000 steps).
    #[pyo3(signature = (q, force, torque, n, allow_outside_limits=false))]
    fn time_steps(
        &mut self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        force: &Bound<'_, PyAny>,
        torque: &Bound<'_, PyAny>,
        n: usize,
        allow_outside_limits: bool,
    ) -> PyResult<f64> {
        if !(1..=MAX_TIMED_STEPS).contains(&n) {
            return Err(PyValueError::new_err(format!(
                "n = {n}: expected 1 to {MAX_TIMED_STEPS} steps"
            )));
        }
        let (q, f, t) = step_inputs(q, force, torque)?;
        check_limits(self.c.robot(), &q, allow_outside_limits)?;
        let start = std::time::Instant::now();
        for k in 0..n {
            if k % 1000 == 999 {
                py.check_signals()?;
            }
            let o = self
                .c
                .step(&mut self.ws, &q, &f, &t, SvfMode::Translate)
                .map_err(|e| StepError::new_err(e.to_string()))?;
            std::hint::black_box(&o.qdot);
        }
        Ok(start.elapsed().as_secs_f64())
    }
}

/// A NumPy matrix handed to Python.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;

/// The TCP pose (4 x 4 homogeneous) and the geometric Jacobian (6 x 7: linear rows, then
/// angular, base frame) at `q`.
#[pyfunction]
#[pyo3(signature = (q, robot=None, base=None, tip=None, allow_outside_limits=false))]
pub fn fk<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    robot: Option<std::path::PathBuf>,
    base: Option<String>,
    tip: Option<String>,
    allow_outside_limits: bool,
) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
    let robot = self::robot(robot, base, tip)?;
    let q = array::<7>("q", q)?;
    check_limits(&robot, &Q7::from(q), allow_outside_limits)?;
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
