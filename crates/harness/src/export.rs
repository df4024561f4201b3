//! The problem exporter: QP instances from the I-VF pipeline, as JSON (our schema, with metadata
//! and every Rust solver's solution) and as qpsolvers `.npz` files, in one output folder.

use crate::states::{random_state, IvfState, StateKind};
use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode};
use ivf_guidance::{beta, GradientMethod, GuidanceParams};
use ivf_ik::{Hessian, MuRule};
use ivf_kinematics::{kuka_lbr_med7_r800, so3};
use ivf_qp::{ClarabelSettings, ClarabelSolver, GoldfarbIdnani, QpProblem, QpSolver};
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::Error;
use rand::SeedableRng;
use serde::Serialize;
use serde_json::Value;
use std::path::PathBuf;

/// What an exported problem folder's manifest records.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExportDetails {
    /// Seed of the random states.
    pub seed: u64,
    /// The problem family.
    pub family: String,
    /// Problems of one family.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub problems: Option<usize>,
    /// The mixed set's random problems.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_problems: Option<usize>,
    /// The mixed set's closed-loop problems.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_loop_problems: Option<usize>,
    /// How the options vary over the problems.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub options: Option<String>,
}

impl ivf_results::manifest::Details for ExportDetails {
    const SCHEMA: &'static str = "ivf-problems/1";
}

/// What to export.
#[derive(Clone, Debug)]
pub struct ExportConfig {
    /// Number of problems.
    pub count: usize,
    /// Random seed.
    pub seed: u64,
    /// Output folder.
    pub out: PathBuf,
    /// Replace an earlier export in `out` (only the files its manifest lists).
    pub force: bool,
    /// Also export this many states sampled along closed-loop runs (family `mixed` only).
    pub closed_loop: usize,
    /// Which problems.
    pub family: Family,
}

/// Problem families.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Random states cycling through the state kinds and back-end options (the reference set).
    Mixed,
    /// Consecutive control steps (1 ms apart) of closed-loop runs of every scheme of exp1 and
    /// exp2, with the experiments' own back-end settings: what a warm start meets.
    ClosedLoop,
    /// The TCP within 5 % of the cone boundary.
    NearBoundary,
    /// The TCP within 0.1-5 mm and 0.06-3 deg of the target.
    NearTarget,
    /// q2, q4 or q6 within 0.05 rad of zero.
    NearSingular,
    /// One or two joints within 1e-6 to 2e-4 rad of a position limit, joint-limit bounds on
    /// (the position-derived velocity bounds active in many of them).
    JointLimits,
    /// General states with the beta Hessian on.
    HessianOn,
    /// General states with the numeric beta gradient.
    NumericGradient,
}

impl Family {
    /// The state kind and back-end settings of problem `k` of a single-purpose family.
    fn state_and_settings(self, k: usize) -> (StateKind, ControlSettings) {
        let base = ControlSettings::default();
        let kind = StateKind::ALL[k % 4];
        match self {
            Family::NearBoundary => (StateKind::NearBoundary, base),
            Family::NearTarget => (StateKind::NearTarget, base),
            Family::NearSingular => (StateKind::NearSingular, base),
            Family::JointLimits => (
                StateKind::NearJointLimit,
                with(&base, |s| s.ik.joint_limits = true),
            ),
            Family::HessianOn => (kind, with(&base, |s| s.ik.hessian = Hessian::Analytic)),
            Family::NumericGradient => (
                kind,
                with(&base, |s| s.beta.gradient = GradientMethod::Numeric),
            ),
            Family::Mixed | Family::ClosedLoop => (kind, options(k / 4)),
        }
    }

    /// Every family, in the order of the documentation.
    pub const ALL: [Family; 8] = [
        Family::Mixed,
        Family::ClosedLoop,
        Family::NearBoundary,
        Family::NearTarget,
        Family::NearSingular,
        Family::JointLimits,
        Family::HessianOn,
        Family::NumericGradient,
    ];

    /// The family's name on the command line (`near-boundary`).
    pub fn option_name(self) -> String {
        self.name().replace('_', "-")
    }

    /// The family named `s` (`near-boundary` or `near_boundary`).
    pub fn parse(s: &str) -> Result<Self, Error> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s.replace('-', "_"))
            .ok_or_else(|| {
                let names: Vec<String> = Self::ALL.iter().map(|f| f.option_name()).collect();
                Error::input(format!(
                    "--family {s:?}: expected one of {}",
                    names.join(", ")
                ))
            })
    }

    /// The family's name in folder names and manifests (`near_boundary`).
    pub fn name(self) -> &'static str {
        match self {
            Family::Mixed => "mixed",
            Family::ClosedLoop => "closed_loop",
            Family::NearBoundary => "near_boundary",
            Family::NearTarget => "near_target",
            Family::NearSingular => "near_singular",
            Family::JointLimits => "joint_limits",
            Family::HessianOn => "hessian_on",
            Family::NumericGradient => "numeric_gradient",
        }
    }
}

/// Most problems of one kind per export (a few hundred are the committed set's size).
pub const MAX_PROBLEMS: usize = 100_000;

/// `base` changed by `change`.
fn with(base: &ControlSettings, change: impl FnOnce(&mut ControlSettings)) -> ControlSettings {
    let mut s = base.clone();
    change(&mut s);
    s
}

/// Back-end options of problem `k`: every combination appears in turn.
fn options(k: usize) -> ControlSettings {
    with(&ControlSettings::default(), |s| {
        s.beta.gradient = if k.is_multiple_of(2) {
            GradientMethod::Analytic
        } else {
            GradientMethod::Numeric
        };
        s.ik.hessian = if k % 4 >= 2 {
            Hessian::Analytic
        } else {
            Hessian::Off
        };
        s.ik.joint_limits = k % 8 >= 4;
        s.beta.mu_rule = if k % 16 >= 8 {
            MuRule::OneSided
        } else {
            MuRule::Symmetric
        };
    })
}

/// One solver's answer to an exported problem (the solution only when solved).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolutionRecord {
    /// The solver's status.
    pub status: String,
    /// Primal solution.
    pub x: Option<Vec<f64>>,
    /// Multipliers of `l <= A x <= u`.
    pub y: Option<Vec<f64>>,
    /// Multipliers of `lb <= x <= ub`.
    pub z: Option<Vec<f64>>,
    /// Iterations.
    pub iterations: u32,
    /// Solve time (us).
    pub solve_time_us: f64,
    /// Primal residual.
    pub primal_residual: f64,
    /// Dual residual.
    pub dual_residual: f64,
}

impl SolutionRecord {
    fn of<const N: usize, const M: usize>(s: &ivf_qp::QpSolution<N, M>) -> Self {
        let solved = s.status.is_solved();
        let list = |v: &[f64]| solved.then(|| v.to_vec());
        SolutionRecord {
            status: s.status.name().into(),
            x: list(s.x.as_slice()),
            y: list(s.y.as_slice()),
            z: list(s.z.as_slice()),
            iterations: s.iterations,
            solve_time_us: s.solve_time.as_secs_f64() * 1e6,
            primal_residual: s.residuals.primal,
            dual_residual: s.residuals.dual,
        }
    }
}

/// The target of an exported problem's state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetRecord {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation as a rotation vector (rad).
    pub rotation_vector: [f64; 3],
}

/// The settings an exported problem was built with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OptionsRecord {
    /// Gradient method of beta.
    pub gradient: String,
    /// Hessian of beta in the cost.
    pub hessian: bool,
    /// Joint limits as bounds.
    pub joint_limits: bool,
    /// mu rule of eq. (13).
    pub mu_rule: String,
    /// Gain of the beta term.
    pub k: f64,
    /// Control period (s).
    pub period: f64,
    /// Speed of the beta term's TCP motion (m/s).
    pub xdot_dmax: f64,
}

/// Where an exported problem came from: the robot state, fixture, wrench and settings.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProblemMetadata {
    /// The robot.
    pub robot: String,
    /// `random` or `closed_loop`.
    pub source: String,
    /// The kind of state.
    pub kind: String,
    /// Joint positions (rad).
    pub q: [f64; 7],
    /// Fixture start (m).
    pub start: [f64; 3],
    /// Target pose.
    pub target: TargetRecord,
    /// Operator force (N).
    pub force: [f64; 3],
    /// Operator torque (N m).
    pub torque: [f64; 3],
    /// beta at the state (deg).
    pub beta_deg: Option<f64>,
    /// The beta term's state.
    pub beta_term: String,
    /// The settings.
    pub options: OptionsRecord,
}

/// An exported problem file (schema `ivf-qp/1`, documented in `problems/README.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProblemDocument {
    /// `ivf-qp/1`.
    pub schema: &'static str,
    /// The problem's name (its file stem).
    pub name: String,
    /// The QP.
    #[serde(flatten)]
    pub qp: ivf_qp::io::QpJson,
    /// Where it came from.
    pub metadata: ProblemMetadata,
    /// Each Rust solver's answer, by name.
    pub solutions: std::collections::BTreeMap<String, SolutionRecord>,
}

/// The JSON document of one problem.
pub fn problem_document(
    name: &str,
    state: &IvfState,
    source: &str,
    settings: &ControlSettings,
    qp: &QpProblem<7, 6>,
    beta_deg: Option<f64>,
    beta_term: &str,
) -> Value {
    // Keyed by solver name. A `Vec` for OSQP's row in builds with it (without, clippy would
    // have an array).
    #[allow(unused_mut, clippy::useless_vec)]
    let mut sols = vec![
        (
            "goldfarb-idnani",
            GoldfarbIdnani::<7, 6>::default().solve(qp),
        ),
        (
            "clarabel",
            ClarabelSolver::<7, 6>::new(ClarabelSettings::default()).solve(qp),
        ),
    ];
    #[cfg(feature = "osqp")]
    sols.push((
        "osqp",
        ivf_qp::OsqpSolver::<7, 6>::new(ivf_qp::OsqpSettings::validation()).solve(qp),
    ));
    let doc = ProblemDocument {
        schema: "ivf-qp/1",
        name: name.into(),
        qp: ivf_qp::io::QpJson::of(qp),
        metadata: ProblemMetadata {
            robot: "KUKA LBR Med 7 R800".into(),
            source: source.into(),
            kind: state.kind.name().into(),
            q: state.q.into(),
            start: state.start.into(),
            target: TargetRecord {
                position: state.target.position.into(),
                rotation_vector: so3::log(&state.target.rotation).into(),
            },
            force: state.force.into(),
            torque: state.torque.into(),
            beta_deg,
            beta_term: beta_term.into(),
            options: OptionsRecord {
                gradient: settings.beta.gradient.name().into(),
                hessian: settings.ik.hessian.is_on(),
                joint_limits: settings.ik.joint_limits,
                mu_rule: settings.beta.mu_rule.name().into(),
                k: settings.beta.k,
                period: settings.control_loop.period,
                xdot_dmax: settings.beta.xdot_dmax,
            },
        },
        solutions: sols
            .iter()
            .map(|(n, s)| (n.to_string(), SolutionRecord::of(s)))
            .collect(),
    };
    // Through a JSON value: its keys in order, as the committed problem files have them.
    serde_json::to_value(doc).expect("a problem document serialises")
}

/// The QP of one control step at `state` with `settings` (the Goldfarb-Idnani back-end builds
/// it), beta there, and the beta term's state.
pub fn problem_of(
    state: &IvfState,
    settings: &ControlSettings,
) -> Result<(QpProblem<7, 6>, Option<f64>, &'static str), Error> {
    let robot = kuka_lbr_med7_r800();
    let c = Controller::for_fixture(
        &robot,
        GuidanceParams::default(),
        &state.start,
        state.target,
        Scheme::Ivf,
        Backend::QP_GOLDFARB_IDNANI,
        settings.clone(),
    )?;
    let mut ws = c.workspace();
    let o = c.step(
        &mut ws,
        &state.q,
        &state.force,
        &state.torque,
        SvfMode::Translate,
    )?;
    let beta_deg = beta::beta(&ws.kin.tcp, &state.target)
        .ok()
        .map(|b| b.beta.to_degrees());
    let qp = ws
        .last_problem()
        .cloned()
        .ok_or_else(|| Error::input("the QP back-end built no QP"))?;
    Ok((qp, beta_deg, o.diagnostics.beta_term.name()))
}

fn write(
    dir: &std::path::Path,
    name: &str,
    doc: &Value,
    qp: &QpProblem<7, 6>,
) -> Result<(), Error> {
    let json_path = dir.join(format!("{name}.json"));
    std::fs::write(
        &json_path,
        serde_json::to_string(doc).expect("serialisable"),
    )
    .map_err(|e| Error::io("write", &json_path, e))?;
    let npz_path = dir.join("npz").join(format!("{name}.npz"));
    let f = std::fs::File::create(&npz_path).map_err(|e| Error::io("write", &npz_path, e))?;
    ivf_qp::npz::write_npz(qp, f).map_err(|e| Error::io("write", &npz_path, e))
}

/// Export: random states over the workspace (cycling through the state kinds and back-end
/// options), or one family; returns what was written, for the user.
pub fn run(args: &ExportConfig) -> Result<String, Error> {
    let max = MAX_PROBLEMS as u64;
    ivf_results::error::check_count("count", args.count as u64, 1, max)?;
    ivf_results::error::check_count("closed-loop", args.closed_loop as u64, 0, max)?;
    let out = OutputDir::create(
        &args.out,
        &OutputOptions::new("export-problems", args.force),
    )?;
    let dir = out.path("");
    out.create_dir("npz")?;
    if args.family == Family::ClosedLoop {
        let states = consecutive_closed_loop_states(args.count, args.seed)?;
        for (k, (scheme, state, settings)) in states.iter().enumerate() {
            let (qp, beta_deg, term) = problem_of(state, settings)?;
            let name = format!("ivf_cl_{scheme}_{k:05}");
            let doc = problem_document(&name, state, "closed_loop", settings, &qp, beta_deg, term);
            write(&dir, &name, &doc, &qp)?;
        }
        out.finish_with(&ExportDetails {
            seed: args.seed,
            family: args.family.name().into(),
            problems: Some(states.len()),
            options: Some(
                "each experiment's own IK settings; consecutive control steps per scheme".into(),
            ),
            ..ExportDetails::default()
        })?;
        return Ok(format!(
            "wrote {} closed-loop problems to {} (JSON) and {}/npz",
            states.len(),
            args.out.display(),
            args.out.display()
        ));
    }
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    if args.family != Family::Mixed {
        for k in 0..args.count {
            let (kind, settings) = args.family.state_and_settings(k);
            let state = random_state(&mut rng, &robot, &params, kind);
            let (qp, beta_deg, term) = problem_of(&state, &settings)?;
            let name = format!("ivf_{}_{k:05}", args.family.name());
            let doc = problem_document(&name, &state, "random", &settings, &qp, beta_deg, term);
            write(&dir, &name, &doc, &qp)?;
        }
        out.finish_with(&ExportDetails {
            seed: args.seed,
            family: args.family.name().into(),
            problems: Some(args.count),
            ..ExportDetails::default()
        })?;
        return Ok(format!(
            "wrote {} {} problems to {} (JSON) and {}/npz",
            args.count,
            args.family.name(),
            args.out.display(),
            args.out.display()
        ));
    }
    for k in 0..args.count {
        let state = random_state(&mut rng, &robot, &params, StateKind::ALL[k % 4]);
        let settings = options(k / 4);
        let (qp, beta_deg, term) = problem_of(&state, &settings)?;
        let name = format!("ivf_{:05}", k);
        let doc = problem_document(&name, &state, "random", &settings, &qp, beta_deg, term);
        write(&dir, &name, &doc, &qp)?;
    }
    let closed = closed_loop_states(args.closed_loop, args.seed)?;
    for (k, state) in closed.iter().enumerate() {
        let settings = options(k);
        let (qp, beta_deg, term) = problem_of(state, &settings)?;
        let name = format!("ivf_cl_{:05}", k);
        let doc = problem_document(&name, state, "closed_loop", &settings, &qp, beta_deg, term);
        write(&dir, &name, &doc, &qp)?;
    }
    out.finish_with(&ExportDetails {
        seed: args.seed,
        family: "mixed".into(),
        random_problems: Some(args.count),
        closed_loop_problems: Some(closed.len()),
        options: Some("problem k cycles: gradient analytic/numeric, hessian off/on, joint limits off/on, mu rule symmetric/one-sided (k / 4 for random, k for closed-loop)".into()),
        ..ExportDetails::default()
    })?;
    Ok(format!(
        "wrote {} random and {} closed-loop problems to {} (JSON) and {}/npz (qpsolvers .npz)",
        args.count,
        closed.len(),
        args.out.display(),
        args.out.display()
    ))
}

/// One recorded closed-loop trial per scheme of the built-in experiments (first subject,
/// qp-goldfarb-idnani): scheme, trajectory, fixture start, target and the experiment's IK settings.
type Run = (
    String,
    Vec<ivf_results::row::TrajectoryRow>,
    nalgebra::Vector3<f64>,
    ivf_guidance::Target,
    ControlSettings,
);

fn closed_loop_runs(seed: u64) -> Result<Vec<Run>, Error> {
    let robot = kuka_lbr_med7_r800();
    let mut runs = Vec::new();
    for name in ["exp1", "exp2"] {
        let e = ivf_sim::Experiment::load(name, &robot)?;
        let subject = ivf_sim::runner::subjects(&e)[0];
        let target = e.target_pose(&robot);
        let start = ivf_control::start_pose(&robot, &e.q0()).translation;
        for &scheme in &e.schemes {
            let setup = e.trial_setup(
                &robot,
                scheme,
                Backend::QP_GOLDFARB_IDNANI,
                ivf_sim::Record::Trajectory,
            );
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let r = ivf_sim::run_trial(&robot, &setup, subject, (0, 0), &mut rng)?;
            runs.push((
                scheme.name().to_string(),
                r.trajectory,
                start,
                target,
                e.control(),
            ));
        }
    }
    Ok(runs)
}

/// The state of the I-VF pipeline at a recorded step.
fn state_at(
    row: &ivf_results::row::TrajectoryRow,
    start: nalgebra::Vector3<f64>,
    target: ivf_guidance::Target,
) -> IvfState {
    IvfState {
        kind: StateKind::General,
        q: ivf_kinematics::Q7::from(row.q),
        start,
        target,
        force: nalgebra::Vector3::from(row.f),
        torque: nalgebra::Vector3::from(row.tau),
    }
}

/// About `n` consecutive control steps (1 ms apart) from a third into a trial of every scheme
/// of the built-in experiments, each with its experiment's IK settings, in scheme and time order.
fn consecutive_closed_loop_states(
    n: usize,
    seed: u64,
) -> Result<Vec<(String, IvfState, ControlSettings)>, Error> {
    let runs = closed_loop_runs(seed)?;
    let per = n.div_ceil(runs.len());
    let mut out = Vec::with_capacity(n);
    for (scheme, traj, start, target, ik) in &runs {
        for row in traj.iter().skip(traj.len() / 3).take(per) {
            if out.len() == n {
                break;
            }
            out.push((scheme.clone(), state_at(row, *start, *target), ik.clone()));
        }
    }
    Ok(out)
}

/// `n` states along closed-loop trials of the built-in experiments (every scheme, first subject,
/// qp-goldfarb-idnani), evenly spaced in time.
fn closed_loop_states(n: usize, seed: u64) -> Result<Vec<IvfState>, Error> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let runs: Vec<_> = closed_loop_runs(seed)?
        .into_iter()
        .map(|(_, traj, start, target, _)| (traj, start, target))
        .collect();
    let per = n.div_ceil(runs.len());
    let mut out = Vec::with_capacity(n);
    for (traj, start, target) in &runs {
        for i in 0..per {
            if out.len() == n || traj.is_empty() {
                break;
            }
            out.push(state_at(&traj[i * (traj.len() - 1) / per], *start, *target));
        }
    }
    Ok(out)
}
