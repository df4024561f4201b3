//! One cell on disk: `DIR/cells/<id>/` written whole (an output folder of ours, kind
//! [`CELL_KIND`]) with, for an experiment cell, its rows (`trials.csv`, no wall-clock columns),
//! beta profiles (`profiles.csv`) and compute times (`timing.csv`), for a timing cell its rows
//! (`results.csv`, `ivf bench-problems`' columns), and a manifest with the command, commit,
//! host, CPU model, SLURM ids and wall time. A cell that failed leaves `DIR/failures/<id>.json` with the
//! message instead (replaced by the next attempt, removed when the cell completes).

use super::plan::{Plan, PlannedCell};
use super::spec::{BenchSpec, CellKind};
use crate::output::{digest, read_manifest, write_csv, OutputDir, OutputOptions};
use crate::{Error, Result};
use ivf_control::Backend;
use ivf_sim::report::{profile_rows, TimingRow};
use ivf_sim::{run_experiment, Experiment, Record, TrialMetrics};
use std::path::{Path, PathBuf};

/// The kind of a cell's output folder.
pub const CELL_KIND: &str = "sweep cell";
/// The cells' folder in a sweep folder.
pub const CELLS: &str = "cells";
/// The failures' folder in a sweep folder.
pub const FAILURES: &str = "failures";
/// An experiment cell's rows.
pub const ROWS: &str = "trials.csv";
/// The files of a complete experiment cell.
pub const CELL_FILES: [&str; 3] = [ROWS, "profiles.csv", "timing.csv"];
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
    /// Written whole.
    Done,
    /// Not written; with the last failure's message, if one was recorded.
    Missing(Option<String>),
    /// A folder is there but does not match its manifest (or has none): never overwritten.
    Broken(String),
}

/// The folder of cell `id`.
pub fn cell_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join(CELLS).join(id)
}

fn failure_path(dir: &Path, id: &str) -> PathBuf {
    dir.join(FAILURES).join(format!("{id}.json"))
}

/// The state of `cell`: complete when its manifest is ours and every file it lists has its
/// size (and, with `full`, its SHA-256).
pub fn state(dir: &Path, kind: CellKind, cell: &PlannedCell, full: bool) -> CellState {
    let d = cell_dir(dir, &cell.id);
    let shown = format!("{CELLS}/{}", cell.id);
    if d.symlink_metadata().is_err() {
        let failure = std::fs::read_to_string(failure_path(dir, &cell.id))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("error")?.as_str().map(str::to_string));
        return CellState::Missing(failure);
    }
    let Some((found, listed)) = read_manifest(&d) else {
        return CellState::Broken(format!(
            "{shown}: no manifest of ours; a complete cell has one (move the folder away to run the cell again)"
        ));
    };
    if found != CELL_KIND {
        return CellState::Broken(format!(
            "{shown}: holds the output of `ivf {found}`, not a cell"
        ));
    }
    for &f in files_of(kind) {
        let Some(l) = listed.iter().find(|l| l.path == f) else {
            return CellState::Broken(format!("{shown}: its manifest lists no {f}"));
        };
        let p = d.join(f);
        let ok = if full {
            digest(&p).is_ok_and(|(b, sha)| b == l.bytes && sha == l.sha256)
        } else {
            p.metadata().is_ok_and(|m| m.len() == l.bytes)
        };
        if !ok {
            return CellState::Broken(format!(
                "{shown}/{f}: does not match its manifest ({} bytes listed); move the folder away to run the cell again",
                l.bytes
            ));
        }
    }
    CellState::Done
}

/// The SLURM ids of this process, when it runs as a SLURM job.
fn slurm_ids() -> serde_json::Value {
    let var = |k: &str| std::env::var(k).ok();
    match var("SLURM_JOB_ID") {
        None => serde_json::Value::Null,
        Some(job) => serde_json::json!({
            "job_id": job,
            "array_job_id": var("SLURM_ARRAY_JOB_ID"),
            "array_task_id": var("SLURM_ARRAY_TASK_ID"),
            "node": var("SLURMD_NODENAME"),
        }),
    }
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

/// Run cell `k` of `plan` into `dir` (the caller checked it is not done). A failure is
/// recorded in `DIR/failures/` and returned.
pub fn run(dir: &Path, plan: &Plan, k: usize, shard: &str) -> Result<f64> {
    let cell = &plan.cells[k];
    let r = run_inner(dir, plan, k, shard);
    let fp = failure_path(dir, &cell.id);
    match &r {
        Ok(_) => {
            if fp.exists() {
                std::fs::remove_file(&fp).map_err(|e| Error::io("remove", &fp, e))?;
            }
        }
        Err(e) => {
            let text = serde_json::json!({
                "cell": cell.id,
                "index": k,
                "error": e.to_string(),
                "host": host(),
                "commit": crate::provenance::COMMIT,
                "slurm": slurm_ids(),
            });
            write_atomic(&fp, format!("{text:#}\n").as_bytes())?;
        }
    }
    r
}

/// Write `bytes` to `path` through a temporary file and a rename: whole or not at all.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let parent = path.parent().expect("a file in a folder");
    std::fs::create_dir_all(parent).map_err(|e| Error::io("create", parent, e))?;
    let name = path.file_name().expect("a file name").to_string_lossy();
    let tmp = parent.join(format!(".{name}.ivf-tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io("write", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io("move", path, e))
}

fn run_inner(dir: &Path, plan: &Plan, k: usize, shard: &str) -> Result<f64> {
    let cell = &plan.cells[k];
    let kind = plan.cell_kind();
    let target = cell_dir(dir, &cell.id);
    let (out, wall, extra) = match kind {
        CellKind::Experiment => {
            let (e, robot, text) = experiment(plan, k)?;
            let out = OutputDir::create(&target, &OutputOptions::new(CELL_KIND, false))?;
            let t0 = std::time::Instant::now();
            let backend = e.backend.unwrap_or(Backend::QP_GOLDFARB_IDNANI);
            backend.require()?;
            let results = run_experiment(&e, &robot, backend, Record::Metrics, &|| {})?;
            let wall = t0.elapsed().as_secs_f64();
            let rows: Vec<TrialMetrics> = results.iter().map(|r| r.metrics.clone()).collect();
            out.write_with(ROWS, |p| write_csv(p, &rows))?;
            out.write_with("profiles.csv", |p| write_csv(p, profile_rows(&results)))?;
            out.write_with("timing.csv", |p| {
                write_csv(p, rows.iter().map(TimingRow::from))
            })?;
            let extra = serde_json::json!({
                "backend": backend.name(),
                "trials": rows.len(),
                "experiment": text,
            });
            (out, wall, extra)
        }
        CellKind::BenchProblems => {
            use crate::bench_problems::{bench, load, SettingsLevel, SolverName};
            let text = plan.config(k)?;
            // Checked (solvers, levels, folders) when `config` resolved it.
            let b: BenchSpec = toml::from_str(&text)
                .map_err(|e| Error::input(format!("cell {}: bench: {e}", cell.id)))?;
            let solvers = b
                .solvers
                .iter()
                .map(|s| SolverName::parse(s))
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
            (
                out,
                wall,
                serde_json::json!({"rows": rows.len(), "experiment": text}),
            )
        }
    };
    let mut manifest = serde_json::json!({
        "cell": cell.id,
        "index": k,
        "seed": cell.seed,
        "factors": plan.factors,
        "levels": cell.levels,
        "shard": shard,
        "host": host(),
        "cpu": ivf_sim::provenance::cpu_model(),
        "threads": rayon::current_num_threads(),
        "slurm": slurm_ids(),
        "wall_time_s": wall,
        "kind": kind.name(),
    });
    if let (Some(m), Some(e)) = (manifest.as_object_mut(), extra.as_object()) {
        m.extend(e.clone());
    }
    out.finish_with(manifest)?;
    Ok(wall)
}

/// The CPU model a complete cell ran on (from its manifest).
pub fn cpu_of(dir: &Path, id: &str) -> Option<String> {
    let text = std::fs::read_to_string(cell_dir(dir, id).join(crate::output::MANIFEST)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("cpu")?.as_str().map(str::to_string)
}
