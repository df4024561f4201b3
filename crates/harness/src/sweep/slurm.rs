//! `ivf sweep slurm`: a SLURM job array whose task `i` runs shard `i` of `N`. SLURM does the
//! distribution; the sweep folder and this binary must be on a file system every node sees.

use super::cell::write_atomic;
use super::status::Status;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The first line after the shebang of every job script we write (so a rewrite never replaces
/// a file of someone else's).
pub const MARKER: &str = "# Written by `ivf sweep slurm`; rewritten by it.";
/// The job script's name in the sweep folder.
pub const SCRIPT: &str = "sweep.sbatch";
/// The record of the shard count, read by `ivf sweep status`.
pub const SHARDS: &str = "slurm.json";

/// Options of the job array.
#[derive(Clone, Debug, Default)]
pub struct ArrayOptions {
    /// Tasks (= shards).
    pub tasks: usize,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`.
    pub time: Option<String>,
    /// `--cpus-per-task` (also the run's `--threads`).
    pub cpus_per_task: usize,
    /// `--mem`.
    pub mem: Option<String>,
    /// At most this many tasks at once (`%K`).
    pub max_parallel: Option<usize>,
    /// Only the shards with missing cells.
    pub missing: bool,
}

fn check_word(opt: &str, v: &Option<String>) -> Result<()> {
    if let Some(v) = v {
        let ok = !v.is_empty()
            && v.len() <= 64
            && v.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"-_.:,+".contains(&b));
        if !ok {
            return Err(Error::input(format!(
                "--{opt} {v:?}: expected a SLURM value of letters, digits and - _ . : , + (at most 64)"
            )));
        }
    }
    Ok(())
}

/// The job script for the sweep in `dir` (absolute), run by `ivf` at `binary` (absolute):
/// `None` when `missing` leaves no shard to run.
pub fn script(dir: &Path, binary: &Path, o: &ArrayOptions) -> Result<Option<String>> {
    crate::error::check_count("tasks", o.tasks as u64, 1, super::shard::MAX_SHARDS as u64)?;
    crate::error::check_count("cpus-per-task", o.cpus_per_task as u64, 1, 1024)?;
    check_word("partition", &o.partition)?;
    check_word("time", &o.time)?;
    check_word("mem", &o.mem)?;
    let plan = super::Plan::load(dir)?;
    let status = Status::of_plan(dir, &plan, o.tasks);
    let exclusive = plan.cell_kind() == super::spec::CellKind::BenchProblems;
    if o.tasks > status.cells {
        return Err(Error::input(format!(
            "--tasks {}: the plan has {} cells; expected at most {} tasks (a task per shard)",
            o.tasks, status.cells, status.cells
        )));
    }
    let shards: Vec<usize> = if o.missing {
        status.unfinished_shards()
    } else {
        (0..o.tasks).collect()
    };
    if shards.is_empty() {
        return Ok(None);
    }
    let mut array = if o.missing {
        shards
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(",")
    } else {
        format!("0-{}", o.tasks - 1)
    };
    if let Some(k) = o.max_parallel {
        crate::error::check_count("max-parallel", k as u64, 1, o.tasks as u64)?;
        array += &format!("%{k}");
    }
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let mut s = format!("#!/bin/bash\n{MARKER}\n#SBATCH --job-name=ivf-sweep\n");
    s += &format!("#SBATCH --array={array}\n");
    s += &format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
    if exclusive {
        // Timing cells share no node: a neighbour's load would be in their wall times.
        s += "#SBATCH --exclusive\n";
    }
    s += &format!(
        "#SBATCH --output={}\n",
        dir.join("slurm").join("%A_%a.out").display()
    );
    for (k, v) in [
        ("partition", &o.partition),
        ("time", &o.time),
        ("mem", &o.mem),
    ] {
        if let Some(v) = v {
            s += &format!("#SBATCH --{k}={v}\n");
        }
    }
    s += "set -euo pipefail\n";
    s += &format!(
        "exec {} sweep run {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --threads {}\n",
        q(binary),
        q(dir),
        o.tasks,
        o.cpus_per_task
    );
    Ok(Some(s))
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// Write the job script (and the shard count) into `dir`; the script's path.
pub fn write(dir: &Path, text: &str, tasks: usize) -> Result<PathBuf> {
    let p = dir.join(SCRIPT);
    if let Ok(old) = std::fs::read_to_string(&p) {
        if old.lines().nth(1) != Some(MARKER) {
            return Err(Error::input(format!(
                "{}: not written by `ivf sweep slurm`; it is not replaced (move it away)",
                p.display()
            )));
        }
    }
    std::fs::create_dir_all(dir.join("slurm")).map_err(|e| Error::io("create", dir, e))?;
    write_atomic(&p, text.as_bytes())?;
    write_atomic(
        &dir.join(SHARDS),
        format!("{}\n", serde_json::json!({ "tasks": tasks })).as_bytes(),
    )?;
    Ok(p)
}

/// The shard count the last `ivf sweep slurm` wrote into `dir` (1 without one).
pub fn recorded_shards(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join(SHARDS))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("tasks")?.as_u64())
        .map_or(1, |n| n.max(1) as usize)
}

/// Submit the job script with `sbatch --parsable`; the job id.
pub fn submit(script: &Path) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::input("--submit: sbatch is not on PATH; expected a SLURM client (or submit the script yourself)")
            } else {
                Error::io("run sbatch on", script, e)
            }
        })?;
    if !out.status.success() {
        return Err(Error::input(format!(
            "sbatch {}: {} ({})",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim(),
            out.status
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints `jobid[;cluster]`.
    Ok(text.trim().split(';').next().unwrap_or("").to_string())
}
