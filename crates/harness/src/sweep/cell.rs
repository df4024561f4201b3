//! One cell on disk: `DIR/cells/<id>/` written whole (an output folder of ours, kind
//! [`CELL_KIND`]) with, for an experiment cell, an experiment's folder
//! ([`ExperimentRun`]: rows, compute times, beta profiles, an empty `paths.csv`, the summary),
//! for a timing cell its rows
//! (`results.csv`, `ivf bench-problems`' columns), and a manifest with the command, commit,
//! host, CPU model, SLURM ids and wall time. A cell that failed leaves `DIR/failures/<id>.json` with the
//! message instead (replaced by the next attempt, removed when the cell completes).

use super::cell_id::CellId;
use super::plan::{Plan, PlannedCell};
use super::spec::{BenchSpec, CellKind};
use ivf_control::Backend;
use ivf_results::output::{digest, write_csv, OutputDir, OutputOptions};
use ivf_results::run::{
    ExperimentRun, RunFacts, SlurmIds, SweepCell, PATHS_CSV, PROFILES_CSV, SUMMARY_TXT, TIMING_CSV,
    TRIALS_CSV,
};
use ivf_results::summary::SUMMARY_JSON;
use ivf_results::TrialRow;
use ivf_results::{Error, Result};
use ivf_sim::rows::{geometry, profile_rows};
use ivf_sim::{run_experiment, Experiment, Record};
use std::path::{Path, PathBuf};

/// The kind of a cell's output folder.
pub const CELL_KIND: &str = "sweep cell";
/// The cells' folder in a sweep folder.
pub const CELLS: &str = "cells";
/// The failures' folder in a sweep folder.
pub const FAILURES: &str = "failures";
/// An experiment cell's rows.
pub const ROWS: &str = TRIALS_CSV;
/// The files of a complete experiment cell (an experiment folder without paths).
pub const CELL_FILES: [&str; 6] = [
    ROWS,
    TIMING_CSV,
    PROFILES_CSV,
    PATHS_CSV,
    SUMMARY_TXT,
    SUMMARY_JSON,
];
/// A timing cell's rows (`ivf bench-problems`' columns).
pub const BENCH_ROWS: &str = "results.csv";

/// The rows file of a cell of `kind`.
pub fn rows_file(kind: CellKind) -> &'static str {
    match kind {
        CellKind::Experiment => ROWS,
        CellKind::BenchProblems => BENCH_ROWS,
    }
}

fn files_of(kind: CellKind) -> &'static [&'static str] {
    match kind {
        CellKind::Experiment => &CELL_FILES,
        CellKind::BenchProblems => &[BENCH_ROWS],
    }
}

/// Where a cell stands.
#[derive(Clone, Debug, PartialEq)]
pub enum CellState {
    /// Written whole, every file as its manifest lists it (size and SHA-256).
    Done,
    /// Not written; with the last failure's message, if one was recorded.
    Missing(Option<String>),
    /// A folder is there but does not match its manifest (or has none, or is another cell's):
    /// never overwritten, never judged.
    Broken(String),
}

/// The folder of cell `id`.
pub fn cell_dir(dir: &Path, id: &CellId) -> PathBuf {
    dir.join(CELLS).join(id.as_str())
}

fn failure_path(dir: &Path, id: &CellId) -> PathBuf {
    dir.join(FAILURES).join(format!("{id}.json"))
}

/// `DIR/name` as a folder of the sweep's own, made when missing: a symbolic link, file or
/// anything else there is refused, so nothing written under it lands outside `DIR`.
pub fn own_folder(dir: &Path, name: &str) -> Result<PathBuf> {
    let p = dir.join(name);
    let made = match std::fs::create_dir(&p) {
        Ok(()) => true,
        // Made by another thread or run, or something else is there: looked at below.
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => false,
        Err(e) => return Err(Error::io("create", &p, e)),
    };
    match p.symlink_metadata() {
        Ok(m) if m.is_dir() => Ok(p),
        Ok(_) if !made => Err(Error::input(format!(
            "{}: not a folder (a symbolic link or a file); a sweep writes only into folders of its own: move it away",
            p.display()
        ))),
        Ok(_) => Err(Error::input(format!("{}: changed as it was made", p.display()))),
        Err(e) => Err(Error::io("read", &p, e)),
    }
}

/// The message of the last recorded failure of `id`, if any.
fn failure_of(dir: &Path, id: &CellId) -> Option<String> {
    let p = failure_path(dir, id);
    if !p.symlink_metadata().ok()?.is_file() {
        return None;
    }
    let bytes = ivf_kinematics::input_file::read_bytes(&p).ok()?;
    let v: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
    v.get("error")?.as_str().map(str::to_string)
}

/// Remove a failure record of `id` that a completed cell left behind.
fn remove_failure(dir: &Path, id: &CellId) -> Result<()> {
    let fp = failure_path(dir, id);
    match fp.symlink_metadata() {
        Ok(m) if m.is_file() || m.file_type().is_symlink() => {
            std::fs::remove_file(&fp).map_err(|e| Error::io("remove", &fp, e))
        }
        _ => Ok(()),
    }
}

/// The state of `cell`: complete when its folder is a folder, its manifest is ours and of this
/// cell, and every file the cell kind has is a regular file with the size and SHA-256 listed.
pub fn state(dir: &Path, kind: CellKind, cell: &PlannedCell) -> CellState {
    let d = cell_dir(dir, &cell.id);
    let shown = format!("{CELLS}/{}", cell.id);
    let again = "move the folder away to run the cell again";
    match d.symlink_metadata() {
        Err(_) => return CellState::Missing(failure_of(dir, &cell.id)),
        Ok(m) if !m.is_dir() => {
            return CellState::Broken(format!(
                "{shown}: not a folder (a symbolic link or a file); {again}"
            ))
        }
        Ok(_) => {}
    }
    let Some(manifest) = ivf_results::output::read_manifest_value(&d) else {
        return CellState::Broken(format!(
            "{shown}: no manifest of ours; a complete cell has one ({again})"
        ));
    };
    let Some((found, listed)) = ivf_results::output::kind_and_listing(&manifest) else {
        return CellState::Broken(format!("{shown}: its manifest lists no files; {again}"));
    };
    if found != CELL_KIND {
        return CellState::Broken(format!(
            "{shown}: holds the output of `ivf {}`, not a cell",
            ivf_kinematics::input_file::truncated(&found, 40)
        ));
    }
    if manifest.get("cell").and_then(|c| c.as_str()) != Some(cell.id.as_str()) {
        return CellState::Broken(format!("{shown}: its manifest is of another cell; {again}"));
    }
    for &f in files_of(kind) {
        let Some(l) = listed.iter().find(|l| l.path == f) else {
            return CellState::Broken(format!("{shown}: its manifest lists no {f}"));
        };
        let ok = digest(&d.join(f)).is_ok_and(|(b, sha)| b == l.bytes && sha == l.sha256);
        if !ok {
            return CellState::Broken(format!(
                "{shown}/{f}: does not match its manifest ({} bytes and a SHA-256 listed); {again}",
                l.bytes
            ));
        }
    }
    CellState::Done
}

/// The rows file of a complete cell, read once and checked against its manifest's SHA-256 (so
/// what is judged is what was checked).
pub fn verified_rows(dir: &Path, kind: CellKind, cell: &PlannedCell) -> Result<Vec<u8>> {
    let d = cell_dir(dir, &cell.id);
    let f = rows_file(kind);
    let p = d.join(f);
    let broken = || {
        Error::input(format!(
            "{}: does not match its manifest; move the cell's folder away to run it again",
            p.display()
        ))
    };
    let (_, listed) = ivf_results::output::read_manifest(&d).ok_or_else(broken)?;
    let l = listed.iter().find(|l| l.path == f).ok_or_else(broken)?;
    if !p.symlink_metadata().is_ok_and(|m| m.is_file()) {
        return Err(broken());
    }
    let bytes = ivf_kinematics::input_file::read_bytes(&p).map_err(|_| broken())?;
    let sha = ivf_results::output::sha256_hex(&bytes);
    if bytes.len() as u64 != l.bytes || sha != l.sha256 {
        return Err(broken());
    }
    Ok(bytes)
}

/// What `DIR/failures/<id>.json` records of a cell's last failed attempt.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FailureRecord {
    /// The cell's id.
    pub cell: String,
    /// Its index in the plan.
    pub index: usize,
    /// What went wrong.
    pub error: String,
    /// The host it ran on.
    pub host: String,
    /// The commit of the binary.
    pub commit: String,
    /// The SLURM job, if it ran as one.
    pub slurm: Option<SlurmIds>,
}

/// This machine's host name.
pub fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_else(|_| "unknown".into())
}

/// The experiment of cell `k`, checked to be the one that was planned, with its arm.
pub fn experiment(plan: &Plan, k: usize) -> Result<(Experiment, ivf_kinematics::Robot7, String)> {
    let text = plan.config(k)?;
    let (e, robot) = Experiment::from_toml_with_robot(
        &text,
        &format!("cell {}", plan.cells[k].id),
        plan.source_dir.clone(),
    )?;
    Ok((e, robot, text))
}

/// What running one cell came to.
#[derive(Clone, Debug, PartialEq)]
pub enum Ran {
    /// Run and written now, in this compute time (s).
    Now(f64),
    /// Another run holds the cell or completed it meanwhile: not this run's to do.
    Elsewhere,
}

/// Run cell `k` of `plan` into `dir` (the caller checked it is not done). A failure is
/// recorded in `DIR/failures/` and returned; a cell that another run holds or completed
/// meanwhile is [`Ran::Elsewhere`], with no record. Whoever completes a cell removes its
/// failure record.
pub fn run(dir: &Path, plan: &Plan, k: usize, shard: &str) -> Result<Ran> {
    let cell = &plan.cells[k];
    let r = run_inner(dir, plan, k, shard);
    let done = || state(dir, plan.cell_kind(), cell) == CellState::Done;
    match r {
        Ok(wall) => {
            remove_failure(dir, &cell.id)?;
            Ok(Ran::Now(wall))
        }
        Err(Error::Busy { .. }) => Ok(Ran::Elsewhere),
        Err(_) if done() => {
            remove_failure(dir, &cell.id)?;
            Ok(Ran::Elsewhere)
        }
        Err(e) => {
            let record = FailureRecord {
                cell: cell.id.to_string(),
                index: k,
                error: e.to_string(),
                host: host(),
                commit: ivf_results::provenance::COMMIT.into(),
                slurm: SlurmIds::of_this_process(),
            };
            let text = serde_json::to_string_pretty(&record).expect("a failure record serialises");
            let failures = own_folder(dir, FAILURES)?;
            write_atomic(
                &failures.join(format!("{}.json", cell.id)),
                format!("{text}\n").as_bytes(),
            )?;
            Err(e)
        }
    }
}

/// Remove the failure record of a cell found complete (a run that failed on it after another
/// completed it, or one killed before it removed the record).
pub fn clear_stale_failure(dir: &Path, cell: &PlannedCell) -> Result<()> {
    remove_failure(dir, &cell.id)
}

/// Write `bytes` to `path` (in an existing folder) through a temporary file and a rename:
/// whole or not at all. The temporary file is made new (`O_EXCL`: a link planted under its
/// name is replaced, never followed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let parent = path.parent().expect("a file in a folder");
    let name = path.file_name().expect("a file name").to_string_lossy();
    let tmp = parent.join(format!(".{name}.ivf-tmp-{}", std::process::id()));
    if tmp.symlink_metadata().is_ok() {
        std::fs::remove_file(&tmp).map_err(|e| Error::io("remove", &tmp, e))?;
    }
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| Error::io("write", &tmp, e))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| Error::io("write", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io("move", path, e))
}

fn run_inner(dir: &Path, plan: &Plan, k: usize, shard: &str) -> Result<f64> {
    let cell = &plan.cells[k];
    own_folder(dir, CELLS)?;
    let target = cell_dir(dir, &cell.id);
    let origin = |wall_time_s| SweepCell {
        cell: cell.id.to_string(),
        index: k,
        factors: plan.factors.clone(),
        levels: cell.levels.clone(),
        shard: shard.into(),
        host: host(),
        cpu: ivf_results::provenance::cpu_model(),
        threads: rayon::current_num_threads(),
        slurm: SlurmIds::of_this_process(),
        wall_time_s,
    };
    match plan.cell_kind() {
        CellKind::Experiment => {
            let (e, robot, text) = experiment(plan, k)?;
            let out = OutputDir::create(&target, &OutputOptions::new(CELL_KIND, false))?;
            let t0 = std::time::Instant::now();
            let backend = e.backend.unwrap_or(Backend::QP_GOLDFARB_IDNANI);
            backend.require()?;
            let results = run_experiment(&e, &robot, backend, Record::Metrics, &|| {})?;
            let wall = t0.elapsed().as_secs_f64();
            let rows: Vec<TrialRow> = results.iter().map(|r| r.metrics.clone()).collect();
            let run = ExperimentRun {
                design: e.design(),
                rows: &rows,
                profiles: &profile_rows(&results),
                paths: &[],
                trajectories: Vec::new(),
            };
            let facts = RunFacts {
                backend: backend.name().into(),
                robot: robot.name.clone(),
                geometry: geometry(&e, &robot),
                experiment: text,
                safety_opt_outs: e.safety.opt_outs().iter().map(|s| s.to_string()).collect(),
            };
            run.write(out, facts, origin(wall))?;
            Ok(wall)
        }
        CellKind::BenchProblems => {
            use crate::bench_problems::{bench, load, SettingsLevel};
            use ivf_qp::SolverKind;
            let text = plan.config(k)?;
            // Checked (solvers, levels, folders) when `config` resolved it.
            let b: BenchSpec = toml::from_str(&text)
                .map_err(|e| Error::input(format!("cell {}: bench: {e}", cell.id)))?;
            let solvers = b
                .solvers
                .iter()
                .map(|s| {
                    s.parse::<SolverKind>()
                        .map_err(|e| Error::input(e.to_string()))
                })
                .collect::<Result<Vec<_>>>()?;
            let levels = b
                .settings
                .iter()
                .map(|s| SettingsLevel::parse(s))
                .collect::<Result<Vec<_>>>()?;
            let out = OutputDir::create(&target, &OutputOptions::new(CELL_KIND, false))?;
            let t0 = std::time::Instant::now();
            let mut rows = Vec::new();
            for d in b.folders(plan.source_dir.as_deref()) {
                rows.extend(bench(
                    &load(&d)?,
                    &solvers,
                    &levels,
                    b.repeat,
                    !b.cold_only,
                )?);
            }
            let wall = t0.elapsed().as_secs_f64();
            out.write_with(BENCH_ROWS, |p| write_csv(p, &rows))?;
            out.finish_with(&BenchCellDetails {
                rows: rows.len(),
                experiment: text,
                origin: origin(wall),
            })?;
            Ok(wall)
        }
    }
}

/// What a timing cell's manifest records: its rows, its workload (TOML) and where it ran.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchCellDetails {
    /// Rows of `results.csv`.
    pub rows: usize,
    /// The cell's `bench-problems` workload (TOML).
    pub experiment: String,
    /// Which cell, where it ran.
    #[serde(flatten)]
    pub origin: SweepCell,
}

impl ivf_results::manifest::Details for BenchCellDetails {
    const SCHEMA: &'static str = "ivf-sweep-bench-cell/1";
}

/// The CPU model a complete cell ran on (from its manifest).
pub fn cpu_of(dir: &Path, id: &CellId) -> Option<String> {
    let v = ivf_results::output::read_manifest_value(&cell_dir(dir, id))?;
    v.get("cpu")?.as_str().map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};
    use ivf_results::run::ExperimentFolder;

    #[test]
    fn a_cell_is_written_whole_once_and_a_changed_file_breaks_it() {
        let p = planned(SMALL);
        let (kind, cell) = (p.plan.cell_kind(), &p.plan.cells[0]);
        assert_eq!(state(&p.dir, kind, cell), CellState::Missing(None));
        assert!(matches!(
            run(&p.dir, &p.plan, 0, "0/1").unwrap(),
            Ran::Now(_)
        ));
        assert_eq!(state(&p.dir, kind, cell), CellState::Done);
        // An experiment's folder with where it ran: the same writer as `ivf experiment`.
        let f = ExperimentFolder::<SweepCell>::open(&cell_dir(&p.dir, &cell.id)).unwrap();
        let d = &f.manifest.details;
        assert_eq!(
            (d.origin.cell.as_str(), d.origin.index),
            (cell.id.as_str(), 0)
        );
        assert_eq!(d.origin.levels, cell.levels);
        assert_eq!(d.origin.shard, "0/1");
        for file in CELL_FILES {
            assert!(f.file(file).is_ok(), "{file}");
        }
        // The other cell is still missing; a changed row breaks this one, never overwritten.
        assert_eq!(
            state(&p.dir, kind, &p.plan.cells[1]),
            CellState::Missing(None)
        );
        let rows = cell_dir(&p.dir, &cell.id).join(ROWS);
        std::fs::write(&rows, "scheme\n").unwrap();
        assert!(matches!(state(&p.dir, kind, cell), CellState::Broken(m) if m.contains(ROWS)));
        assert!(verified_rows(&p.dir, kind, cell).is_err());
    }

    #[test]
    fn a_file_is_replaced_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("f.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file is left");
    }
}
