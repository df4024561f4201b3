//! The solver comparison of Rust solvers: every problem of an exported set solved by each Rust solver by one
//! protocol (the one the DAQP comparison uses): each problem `--repeat` times, cold (solver
//! state reset before each solve) and warm (after solving the previous problem of the folder,
//! in name order, the first after the last: consecutive closed-loop states warm-start each other,
//! unrelated random states measure what a rejected warm start costs). Runtime = wall time of `solve()`; the row keeps
//! the best (qpbenchmark's `runtime`) and the median of the repeats. Rows are in qpbenchmark's
//! results columns, so one file holds Rust and Python solvers.

use ivf_qp::{
    ClarabelSettings, ClarabelSolver, GoldfarbIdnani, GoldfarbIdnaniSettings, LinearSolver,
    QpProblem, QpSolution, QpSolver, SolverKind,
};
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::Error;
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Accuracy levels, as qpbenchmark names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SettingsLevel {
    /// Each solver's settings as the workbench uses them.
    Default,
    /// Absolute tolerances 1e-9, relative 0 (qpbenchmark's high_accuracy).
    HighAccuracy,
    /// Absolute tolerances 1e-3, relative 0 (qpbenchmark's low_accuracy).
    LowAccuracy,
}

impl SettingsLevel {
    /// The level named `s` (qpbenchmark's names).
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s {
            "default" => Ok(SettingsLevel::Default),
            "high_accuracy" => Ok(SettingsLevel::HighAccuracy),
            "low_accuracy" => Ok(SettingsLevel::LowAccuracy),
            other => Err(Error::input(format!(
                "--settings {other:?}: expected default, high_accuracy or low_accuracy"
            ))),
        }
    }

    /// qpbenchmark's name of the level.
    pub fn name(self) -> &'static str {
        match self {
            SettingsLevel::Default => "default",
            SettingsLevel::HighAccuracy => "high_accuracy",
            SettingsLevel::LowAccuracy => "low_accuracy",
        }
    }
}

/// What `bench-problems` runs.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Folders of exported problems; warm starts run within a folder.
    pub dirs: Vec<PathBuf>,
    /// Solvers.
    pub solvers: Vec<SolverKind>,
    /// Accuracy levels.
    pub settings: Vec<SettingsLevel>,
    /// Solves per problem and mode.
    pub repeat: u64,
    /// Leave out the warm-start rows.
    pub cold_only: bool,
    /// Output folder (`results.csv`, `manifest.json`), if any.
    pub out: Option<PathBuf>,
    /// Replace an earlier output of `bench-problems` in `out`.
    pub force: bool,
}

/// One results row: qpbenchmark's columns first, then ours.
#[derive(Clone, Debug, Serialize)]
pub struct ResultRow {
    /// `family/name`: the folder's name and the file stem.
    pub problem: String,
    /// Solver as timed here: `goldfarb-idnani` (ours), `clarabel-rust`, `osqp-rust` (the Rust
    /// crates, apart from qpbenchmark's Python rows); `-warm` for warm-started rows.
    pub solver: String,
    /// Accuracy level.
    pub settings: String,
    /// Best wall time of the repeats (s).
    pub runtime: f64,
    /// Solved.
    pub found: bool,
    /// Largest constraint violation.
    pub primal_residual: f64,
    /// `|P x + q + A'y + z|_inf`.
    pub dual_residual: f64,
    /// qpsolvers' duality gap.
    pub duality_gap: f64,
    /// `|cost - reference cost|`, the reference being the file's stored Clarabel solution (or
    /// the dense one); empty without one.
    pub cost_error: Option<f64>,
    /// Iterations of the timed solve.
    pub iterations: u32,
    /// Median wall time of the repeats (s).
    pub runtime_median: f64,
    /// Repeats.
    pub repeat: u64,
    /// Problem family (the folder's name).
    pub family: String,
    /// Cold or warm.
    pub start: &'static str,
    /// How the runtime was measured.
    pub runtime_source: &'static str,
}

/// A problem of the folder with its name and reference cost.
pub struct Loaded {
    /// `family/stem`.
    pub name: String,
    /// The QP.
    pub problem: QpProblem<7, 6>,
    /// Cost of the file's stored Clarabel (or dense) solution.
    pub reference_cost: Option<f64>,
}

/// Every `*.json` problem of `dir`, in name order.
pub fn load(dir: &Path) -> Result<Vec<Loaded>, Error> {
    let files = problem_files(dir)?;
    load_files(dir, &files)
}

/// The `*.json` problem files of `dir` (its manifest aside), in name order; an error when it
/// holds none.
pub fn problem_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::input(format!("{}: cannot read the folder: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && p.file_stem().is_some_and(|s| s != "manifest")
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::input(format!(
            "{}: no .json problem files; expected a folder of exported problems (ivf export-problems)",
            dir.display()
        )));
    }
    Ok(files)
}

fn load_files(dir: &Path, files: &[PathBuf]) -> Result<Vec<Loaded>, Error> {
    let family = std::fs::canonicalize(dir)
        .ok()
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().to_string()))
        .unwrap_or_else(|| "problems".into());
    files
        .iter()
        .map(|f| {
            let text = ivf_kinematics::input_file::read_text(f)
                .map_err(|e| Error::input(format!("cannot read {e}")))?;
            let doc: Value = serde_json::from_str(&text)
                .map_err(|e| Error::input(format!("{}: not JSON: {e}", f.display())))?;
            let problem = ivf_qp::io::from_json::<7, 6>(&doc)
                .map_err(|e| Error::input(format!("{}: {e}", f.display())))?;
            let reference_cost = ["clarabel", "goldfarb-idnani"].iter().find_map(|s| {
                let sol = doc.get("solutions")?.get(s)?;
                (sol.get("status")?.as_str()? == "solved").then_some(())?;
                let x: Vec<f64> = sol
                    .get("x")?
                    .as_array()?
                    .iter()
                    .map(|v| v.as_f64())
                    .collect::<Option<_>>()?;
                (x.len() == 7).then(|| problem.objective(&nalgebra::SVector::from_column_slice(&x)))
            });
            let stem = f.file_stem().unwrap_or_default().to_string_lossy();
            Ok(Loaded {
                name: format!("{family}/{stem}"),
                problem,
                reference_cost,
            })
        })
        .collect()
}

/// A solver at a settings level.
fn make(solver: SolverKind, level: SettingsLevel) -> Result<Box<dyn QpSolver<7, 6>>, Error> {
    // qpbenchmark's levels: an absolute tolerance, relative tolerances 0.
    let abs = match level {
        SettingsLevel::Default => None,
        SettingsLevel::HighAccuracy => Some(1e-9),
        SettingsLevel::LowAccuracy => Some(1e-3),
    };
    if !solver.available() {
        return Err(Error::input(format!(
            "--solver {solver}: not in this build (rebuild with -p ivf-cli --features {})",
            solver.feature().unwrap_or("?")
        )));
    }
    Ok(match solver {
        // As in the control loop (residuals are computed after the timing, for every solver);
        // at high accuracy with the closed-form refinement, which makes the multipliers exact.
        SolverKind::GoldfarbIdnani => Box::new(GoldfarbIdnani::<7, 6>::new(
            GoldfarbIdnaniSettings::control_loop().refine(level == SettingsLevel::HighAccuracy),
        )),
        SolverKind::Clarabel(linear_solver) => {
            let mut s = ClarabelSettings {
                linear_solver,
                ..ClarabelSettings::default()
            };
            if let Some(t) = abs {
                s.tol = t;
            }
            Box::new(ClarabelSolver::<7, 6>::new(s))
        }
        #[cfg(feature = "osqp")]
        SolverKind::Osqp => {
            let mut s = ivf_qp::OsqpSettings::default();
            if let Some(a) = abs {
                s.eps_abs = a;
                s.eps_rel = 0.0;
            }
            Box::new(ivf_qp::OsqpSolver::<7, 6>::new(s))
        }
        #[cfg(not(feature = "osqp"))]
        SolverKind::Osqp => {
            return Err(Error::input(
                "--solver osqp: not in this build of the harness (rebuild with -p ivf-cli --features osqp)",
            ))
        }
    })
}

fn row_name(solver: SolverKind) -> &'static str {
    match solver {
        SolverKind::GoldfarbIdnani => "goldfarb-idnani",
        SolverKind::Clarabel(LinearSolver::Qdldl) => "clarabel-rust",
        SolverKind::Clarabel(LinearSolver::Faer) => "clarabel-faer-rust",
        SolverKind::Osqp => "osqp-rust",
    }
}

/// Time `repeat` solves of `p` after `before` (reset first; `before` solved untimed).
fn time_solves(
    s: &mut dyn QpSolver<7, 6>,
    p: &QpProblem<7, 6>,
    before: Option<&QpProblem<7, 6>>,
    repeat: u64,
) -> (Vec<f64>, QpSolution<7, 6>) {
    let mut times = Vec::with_capacity(repeat as usize);
    let mut last = None;
    for _ in 0..repeat {
        s.reset();
        if let Some(b) = before {
            std::hint::black_box(s.solve(b));
        }
        let t0 = Instant::now();
        let sol = s.solve(std::hint::black_box(p));
        times.push(t0.elapsed().as_secs_f64());
        last = Some(sol);
    }
    times.sort_by(f64::total_cmp);
    (times, last.expect("repeat >= 1"))
}

fn row(
    l: &Loaded,
    family: &str,
    solver: String,
    level: SettingsLevel,
    start: &'static str,
    times: &[f64],
    sol: &QpSolution<7, 6>,
) -> ResultRow {
    let solved = sol.status.is_solved();
    let (pr, dr, gap, cost) = if solved {
        // Computed here, outside the timed solve, the same way for every solver.
        let r = l.problem.residuals(&sol.x, &sol.y, &sol.z);
        (
            r.primal,
            r.dual,
            l.problem.duality_gap(&sol.x, &sol.y, &sol.z),
            l.reference_cost
                .map(|c| (l.problem.objective(&sol.x) - c).abs()),
        )
    } else {
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, None)
    };
    // A solution whose residuals overflow (data near the f64 limit) is not a solution.
    let found = solved && pr.is_finite() && dr.is_finite() && gap.is_finite();
    ResultRow {
        problem: l.name.clone(),
        solver,
        settings: level.name().into(),
        runtime: times[0],
        found,
        primal_residual: pr,
        dual_residual: dr,
        duality_gap: gap,
        cost_error: cost,
        iterations: sol.iterations,
        runtime_median: times[times.len() / 2],
        repeat: times.len() as u64,
        family: family.into(),
        start,
        runtime_source: "wall time of solve(), best of repeat",
    }
}

/// Median and 90th percentile (nearest rank) of `v`, sorted in place.
fn median_p90(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let p90 = ((0.9 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    (v[v.len() / 2], v[p90])
}

/// Solve everything; rows in problem order within each (level, solver, start).
pub fn bench(
    problems: &[Loaded],
    solvers: &[SolverKind],
    levels: &[SettingsLevel],
    repeat: u64,
    warm: bool,
) -> Result<Vec<ResultRow>, Error> {
    let mut rows = Vec::new();
    for &level in levels {
        for &solver in solvers {
            let mut s = make(solver, level)?;
            for (k, l) in problems.iter().enumerate() {
                let family = l.name.split('/').next().unwrap_or("").to_string();
                let (times, sol) = time_solves(s.as_mut(), &l.problem, None, repeat);
                rows.push(row(
                    l,
                    &family,
                    row_name(solver).into(),
                    level,
                    "cold",
                    &times,
                    &sol,
                ));
                if warm && SolverKind::warm_starts(solver) && problems.len() > 1 {
                    // The previous problem of the folder; the first problem follows the last.
                    let prev = &problems[(k + problems.len() - 1) % problems.len()].problem;
                    let (times, sol) = time_solves(s.as_mut(), &l.problem, Some(prev), repeat);
                    let name = format!("{}-warm", row_name(solver));
                    rows.push(row(l, &family, name, level, "warm", &times, &sol));
                }
            }
        }
    }
    Ok(rows)
}

/// The text summary: per (level, solver), problems solved, median and p90 of the best times.
pub fn summary(rows: &[ResultRow]) -> String {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.settings.clone(), r.solver.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut s = format!(
        "{:<14} {:<28} {:>9} {:>12} {:>12} {:>14}\n",
        "settings", "solver", "found", "median (us)", "p90 (us)", "median of med."
    );
    for (level, solver) in keys {
        let mine: Vec<&ResultRow> = rows
            .iter()
            .filter(|r| r.settings == level && r.solver == solver)
            .collect();
        let mut best: Vec<f64> = mine
            .iter()
            .filter(|r| r.found)
            .map(|r| r.runtime * 1e6)
            .collect();
        let mut med: Vec<f64> = mine
            .iter()
            .filter(|r| r.found)
            .map(|r| r.runtime_median * 1e6)
            .collect();
        let (m, p90) = median_p90(&mut best);
        let (mm, _) = median_p90(&mut med);
        s += &format!(
            "{:<14} {:<28} {:>9} {:>12.3} {:>12.3} {:>14.3}\n",
            level,
            solver,
            format!("{}/{}", best.len(), mine.len()),
            m,
            p90,
            mm
        );
    }
    s
}

/// Most solves per problem and mode.
pub const MAX_REPEAT: u64 = 100_000;

/// Run the comparison; returns the summary text (and writes `out`, if given).
pub fn run(args: &BenchConfig) -> Result<String, Error> {
    ivf_results::error::check_count("repeat", args.repeat, 1, MAX_REPEAT)?;
    // The output folder is claimed before any solve: a refusal costs no compute.
    let out = match &args.out {
        Some(o) => {
            let mut opts = OutputOptions::new("bench-problems", args.force);
            for d in &args.dirs {
                opts = opts.protecting(d);
            }
            Some(OutputDir::create(o, &opts)?)
        }
        None => None,
    };
    for &s in &args.solvers {
        make(s, SettingsLevel::Default)?;
    }
    let mut rows = Vec::new();
    let mut count = 0;
    for dir in &args.dirs {
        let problems = load(dir)?;
        count += problems.len();
        let warm = !args.cold_only;
        rows.extend(bench(
            &problems,
            &args.solvers,
            &args.settings,
            args.repeat,
            warm,
        )?);
    }
    let dirs: Vec<String> = args.dirs.iter().map(|d| d.display().to_string()).collect();
    let mut text = format!(
        "{count} problems from {}, {} solves per problem and mode (best and median wall time of solve())\n",
        dirs.join(", "),
        args.repeat
    );
    text += &summary(&rows);
    if let (Some(out), Some(shown)) = (out, &args.out) {
        write_rows(out, &rows, args)?;
        text += &format!(
            "rows: {} (provenance: manifest.json beside it)",
            shown.join("results.csv").display(),
        );
    } else {
        text.pop();
    }
    Ok(text)
}

/// How `bench-problems` times a solve.
const RUNTIME: &str = "wall time of QpSolver::solve() (validation, factorisation, solve, multipliers; the dense solver without KKT residuals, as in the control loop), best of repeat; residual columns computed afterwards for every solver; cold = reset() before each solve, warm = after solving the previous problem of the folder (the first after the last)";

/// What a `bench-problems` folder's manifest records.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchDetails {
    /// The problem folders.
    pub dirs: Vec<String>,
    /// Solves per problem and solver (the best is kept).
    pub repeat: u64,
    /// Rows of `results.csv`.
    pub rows: usize,
    /// What the runtime column measures.
    pub runtime: String,
}

impl ivf_results::manifest::Details for BenchDetails {
    const SCHEMA: &'static str = "ivf-bench-problems/1";
}

/// Write the rows and the manifest into the output folder, whole.
fn write_rows(out: OutputDir, rows: &[ResultRow], args: &BenchConfig) -> Result<(), Error> {
    out.write_with("results.csv", |p| ivf_results::output::write_csv(p, rows))?;
    out.finish_with(&BenchDetails {
        dirs: args.dirs.iter().map(|d| d.display().to_string()).collect(),
        repeat: args.repeat,
        rows: rows.len(),
        runtime: RUNTIME.into(),
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed() -> Vec<Loaded> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../problems/ivf_reference");
        load(&dir).unwrap().into_iter().take(12).collect()
    }

    #[test]
    fn rows_hold_qpbenchmark_columns_and_agree_with_the_stored_solutions() {
        let p = committed();
        let rows = bench(
            &p,
            &[
                SolverKind::GoldfarbIdnani,
                SolverKind::Clarabel(LinearSolver::Qdldl),
            ],
            &[SettingsLevel::Default],
            3,
            true,
        )
        .unwrap();
        // 12 cold rows per solver, 12 warm rows for the dense solver.
        assert_eq!(rows.len(), 12 + 12 + 12);
        for r in rows.iter().filter(|r| r.found) {
            assert!(r.problem.starts_with("ivf_reference/ivf_"));
            assert!(r.runtime > 0.0 && r.runtime <= r.runtime_median);
            assert!(r.primal_residual < 1e-8 && r.dual_residual < 1e-8, "{r:?}");
            assert!(r.cost_error.is_some_and(|c| c < 1e-6), "{r:?}");
        }
        let dense_found = rows
            .iter()
            .filter(|r| r.solver == "goldfarb-idnani" && r.found)
            .count();
        assert!(dense_found >= 10, "{dense_found}");
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&rows[0]).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert!(text.starts_with("problem,solver,settings,runtime,found,primal_residual,dual_residual,duality_gap,cost_error,iterations"), "{text}");
        let s = summary(&rows);
        assert!(
            s.contains("goldfarb-idnani-warm") && s.contains("clarabel-rust"),
            "{s}"
        );
    }

    /// ivf_00034 has its delta/h rows as equalities (beta term off), ivf_00035 as intervals;
    /// the warm start once re-added row 2 as an equality and pinned it at a bound (cost 39.07
    /// instead of 0.383).
    #[test]
    fn warm_start_after_equality_rows_gives_the_cold_answer() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../problems/ivf_reference");
        let all = load(&dir).unwrap();
        let k = all
            .iter()
            .position(|l| l.name.ends_with("ivf_00035"))
            .unwrap();
        let mut warm = GoldfarbIdnani::<7, 6>::default();
        warm.solve(&all[k - 1].problem);
        let w = warm.solve(&all[k].problem);
        let c = GoldfarbIdnani::<7, 6>::default().solve(&all[k].problem);
        assert!((w.x - c.x).amax() < 1e-9, "warm {} cold {}", w.x, c.x);
        assert!(w.residuals.complementarity < 1e-9, "{:?}", w.residuals);
    }

    #[test]
    fn median_and_p90_by_nearest_rank() {
        let mut v: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(median_p90(&mut v), (6.0, 9.0));
    }
}

#[cfg(test)]
mod refine_tests {
    use super::*;

    /// Every committed problem folder, loaded (in directory order; problems in file order).
    fn committed_folders() -> Vec<Vec<Loaded>> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../problems");
        std::fs::read_dir(&root)
            .unwrap()
            .map(|d| d.unwrap().path())
            .filter(|d| d.is_dir())
            .map(|d| load(&d).unwrap())
            .collect()
    }

    /// The control loop reads only `x`: without the closed-form refinement it stays within
    /// 1e-9 of the refined one (relative to |x|) on every committed problem. (The multipliers
    /// are what the refinement repairs: their dual residual grows to 1e-5 without it.)
    #[test]
    fn unrefined_x_equals_the_refined_one_on_every_committed_problem() {
        let mut worst = 0.0f64;
        let mut n = 0;
        for folder in committed_folders() {
            for l in folder {
                let a = GoldfarbIdnani::<7, 6>::default().solve(&l.problem);
                let b =
                    GoldfarbIdnani::<7, 6>::new(GoldfarbIdnaniSettings::default().refine(false))
                        .solve(&l.problem);
                assert_eq!(a.status, b.status, "{}", l.name);
                if a.status.is_solved() {
                    worst = worst.max((a.x - b.x).amax() / (1.0 + a.x.amax()));
                    n += 1;
                }
            }
        }
        assert!(n > 700, "{n}");
        assert!(worst < 1e-9, "worst relative x difference {worst:e}");
        println!("unrefined vs refined x on {n} problems: worst relative difference {worst:e}");
    }

    /// With refinement on, a kept warm guess meets the KKT conditions as tightly as a refined
    /// cold solve: warm starts chained through every committed folder (as `bench-problems`
    /// runs them) keep primal and dual residuals below 1e-9. Without the guess's refinement
    /// step the dual residual reached 4e-7 (ivf_reference/ivf_cl_00015: cond(P) 1e6,
    /// multipliers near 1e5).
    #[test]
    fn refined_warm_guesses_meet_the_kkt_conditions_on_every_committed_problem() {
        let (mut worst, mut kept) = (ivf_qp::Residuals::default(), 0);
        for folder in committed_folders() {
            let mut warm = GoldfarbIdnani::<7, 6>::default();
            for l in folder {
                let s = warm.solve(&l.problem);
                if s.status.is_solved() {
                    // One iteration: the guess was kept (a cold solve of these problems
                    // appends at least their equalities).
                    kept += usize::from(s.iterations == 1);
                    worst.primal = worst.primal.max(s.residuals.primal);
                    worst.dual = worst.dual.max(s.residuals.dual);
                }
            }
        }
        assert!(kept > 200, "{kept} guesses kept");
        assert!(worst.primal < 1e-9 && worst.dual < 1e-9, "{worst:?}");
    }
}
