//! `ivf sweep slurm`: a SLURM job array whose task `i` runs shard `i` of `N`. SLURM does the
//! distribution; the sweep folder and this binary must be on a file system every node sees.

use super::cell::write_atomic;
use super::status::Status;
use ivf_results::output::sha256_hex;
use ivf_results::{Error, Result};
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
    ivf_results::error::check_count("tasks", o.tasks as u64, 1, super::shard::MAX_SHARDS as u64)?;
    ivf_results::error::check_count("cpus-per-task", o.cpus_per_task as u64, 1, 1024)?;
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
        ivf_results::error::check_count("max-parallel", k as u64, 1, o.tasks as u64)?;
        array += &format!("%{k}");
    }
    let sh = |what: &str, p: &Path| shell_word(what, p);
    let mut s = format!("#!/bin/bash\n{MARKER}\n#SBATCH --job-name=ivf-sweep\n");
    s += &format!("#SBATCH --array={array}\n");
    s += &format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
    if exclusive {
        // Timing cells share no node: a neighbour's load would be in their wall times.
        s += "#SBATCH --exclusive\n";
    }
    s += &format!(
        "#SBATCH --output={}\n",
        sbatch_word("the sweep folder", &dir.join("slurm").join("%A_%a.out"))?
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
        sh("the ivf binary", binary)?,
        sh("the sweep folder", dir)?,
        o.tasks,
        o.cpus_per_task
    );
    Ok(Some(s))
}

/// A path as text for the job script: refused (exit 2) when it holds a newline, carriage
/// return or NUL, which no quoting keeps on its line.
fn script_text(what: &str, p: &Path) -> Result<String> {
    let text = p.to_str().ok_or_else(|| {
        Error::input(format!(
            "{what} {}: not UTF-8; expected a path the job script can name",
            p.display()
        ))
    })?;
    if text.contains(['\n', '\r', '\0']) {
        return Err(Error::input(format!(
            "{what} {:?}: holds a newline, carriage return or NUL; expected a path on one line (move the folder)",
            ivf_kinematics::input_file::truncated(text, 80)
        )));
    }
    Ok(text.to_string())
}

/// A path for the shell lines of the job script: single-quoted, every `'` closed, escaped and
/// reopened, so bash reads it as one word whatever it holds.
fn shell_word(what: &str, p: &Path) -> Result<String> {
    Ok(format!(
        "'{}'",
        script_text(what, p)?.replace('\'', "'\\''")
    ))
}

/// A path for an `#SBATCH` line, which sbatch reads with its own rules (quotes, backslashes
/// and `#` mean something there): only letters, digits and `/ _ . , : + = % @ ~ -` are
/// written, anything else is refused naming the path.
fn sbatch_word(what: &str, p: &Path) -> Result<String> {
    let text = script_text(what, p)?;
    let safe = |c: char| c.is_ascii_alphanumeric() || "/_.,:+=%@~-".contains(c);
    if let Some(c) = text.chars().find(|&c| !safe(c)) {
        return Err(Error::input(format!(
            "{what} {text:?}: holds {c:?}, which an #SBATCH line would read differently; expected a path of letters, digits and / _ . , : + = @ ~ - (move the sweep folder)"
        )));
    }
    Ok(text)
}

/// The format marker of `slurm.json`.
pub const SLURM_FORMAT: &str = "ivf-sweep-slurm/1";

/// `slurm.json`: the shard count `ivf sweep status` reads, and the SHA-256 of the job script
/// written with it (so a rewrite replaces only that script, unchanged).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmRecord {
    /// [`SLURM_FORMAT`].
    pub format: String,
    /// Tasks (= shards).
    pub tasks: usize,
    /// SHA-256 of `sweep.sbatch` as written.
    pub script_sha256: String,
}

/// What stands at `p`: `None` when nothing, the bytes of a regular file, or an error naming
/// what it is instead (it is not opened).
fn regular_or_nothing(p: &Path) -> Result<Option<Vec<u8>>> {
    match p.symlink_metadata() {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io("read", p, e)),
        Ok(m) if m.is_file() => ivf_kinematics::input_file::read_bytes(p)
            .map(Some)
            .map_err(|e| Error::input(e.to_string())),
        Ok(m) => Err(Error::input(format!(
            "{}: is {}, not a file ivf wrote; it is not replaced (move it away)",
            p.display(),
            if m.file_type().is_symlink() {
                "a symbolic link"
            } else if m.is_dir() {
                "a folder"
            } else {
                "a FIFO, socket or device"
            }
        ))),
    }
}

/// The record `DIR/slurm.json` holds: `None` without one; an error when it is not a regular
/// file of ours.
pub fn read_record(dir: &Path) -> Result<Option<SlurmRecord>> {
    let p = dir.join(SHARDS);
    let Some(bytes) = regular_or_nothing(&p)? else {
        return Ok(None);
    };
    let r: SlurmRecord = serde_json::from_slice(&bytes).map_err(|_| {
        Error::input(format!(
            "{}: not the record of `ivf sweep slurm` (format {SLURM_FORMAT}); run `ivf sweep slurm` again, or pass --shards N",
            p.display()
        ))
    })?;
    let n = super::shard::MAX_SHARDS;
    if r.format != SLURM_FORMAT || !(1..=n).contains(&r.tasks) {
        return Err(Error::input(format!(
            "{}: tasks = {}: expected 1 to {n} in a record of format {SLURM_FORMAT}; run `ivf sweep slurm` again, or pass --shards N",
            p.display(),
            r.tasks
        )));
    }
    Ok(Some(r))
}

/// Write the job script (and the shard count) into `dir`; the script's path. An existing
/// `sweep.sbatch` is replaced only when it is a regular file with our marker whose SHA-256 is
/// the one `slurm.json` recorded (unchanged since we wrote it); `slurm.json` only when it is
/// our record.
pub fn write(dir: &Path, text: &str, tasks: usize) -> Result<PathBuf> {
    let p = dir.join(SCRIPT);
    let record = read_record(dir)?;
    if let Some(old) = regular_or_nothing(&p)? {
        let marked = old.split(|&b| b == b'\n').nth(1) == Some(MARKER.as_bytes());
        let unchanged = record
            .as_ref()
            .is_some_and(|r| r.script_sha256 == sha256_hex(&old));
        if !(marked && unchanged) {
            return Err(Error::input(format!(
                "{}: {}; it is not replaced (move it away)",
                p.display(),
                if marked {
                    "changed since `ivf sweep slurm` wrote it"
                } else {
                    "not written by `ivf sweep slurm`"
                }
            )));
        }
    }
    super::cell::own_folder(dir, "slurm")?;
    write_atomic(&p, text.as_bytes())?;
    let r = SlurmRecord {
        format: SLURM_FORMAT.into(),
        tasks,
        script_sha256: sha256_hex(text.as_bytes()),
    };
    let json = serde_json::to_string_pretty(&r).expect("a record serialises");
    write_atomic(&dir.join(SHARDS), format!("{json}\n").as_bytes())?;
    Ok(p)
}

/// The shard count the last `ivf sweep slurm` wrote into `dir` (1 without one); an error
/// when `slurm.json` is there but not our record.
pub fn recorded_shards(dir: &Path) -> Result<usize> {
    Ok(read_record(dir)?.map_or(1, |r| r.tasks))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};

    fn options(tasks: usize) -> ArrayOptions {
        ArrayOptions {
            tasks,
            partition: Some("short".into()),
            time: Some("0:10:00".into()),
            cpus_per_task: 2,
            mem: None,
            max_parallel: Some(1),
            missing: false,
        }
    }

    #[test]
    fn the_job_script_is_one_task_per_shard() {
        let p = planned(SMALL);
        let text = script(&p.dir, Path::new("/opt/ivf it's/ivf"), &options(2))
            .unwrap()
            .unwrap();
        let shown = text.replace(p.dir.to_str().unwrap(), "SWEEP");
        insta::assert_snapshot!(shown);
        let path = write(&p.dir, &text, 2).unwrap();
        assert_eq!(recorded_shards(&p.dir).unwrap(), 2);
        // Our own script is replaced; a file of someone else's in its place is not.
        write(&p.dir, &text, 2).unwrap();
        std::fs::write(&path, "#!/bin/bash\necho mine\n").unwrap();
        let e = write(&p.dir, &text, 2).unwrap_err().to_string();
        assert!(e.contains("sweep.sbatch"), "{e}");
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "#!/bin/bash\necho mine\n"
        );
        // More tasks than cells, and a --time sbatch would misread, are refused.
        assert!(script(&p.dir, Path::new("/ivf"), &options(3)).is_err());
        let bad = ArrayOptions {
            time: Some("1:00 #x".into()),
            ..options(2)
        };
        assert!(script(&p.dir, Path::new("/ivf"), &bad).is_err());
    }
}
