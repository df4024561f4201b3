//! `ivf sweep`: plan a grid of experiment runs, run it by shards (here or as a SLURM job array),
//! follow it, merge it, judge the paper's claims on it.

use clap::{Args, Subcommand};
use ivf_harness::sweep::{self, merge, run, slurm, Plan, Shard, Status, Sweep};
use ivf_results::Error;
use std::path::PathBuf;

/// Arguments of `ivf sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: SweepCommand,
}

#[derive(Subcommand, Debug)]
enum SweepCommand {
    /// Expand a sweep file into its cells: DIR/plan.json.
    Plan {
        /// The sweep file (TOML).
        file: PathBuf,
        /// The sweep folder (new or empty; one holding the same plan is left as it is).
        #[arg(long)]
        out: PathBuf,
        /// Plan a grid of more than a million cells.
        #[arg(long)]
        allow_large: bool,
    },
    /// Run the missing cells of one shard (cell k belongs to shard k mod N).
    Run {
        /// The sweep folder.
        dir: PathBuf,
        /// Shard I of N (0 <= I < N).
        #[arg(long, default_value = "0/1")]
        shard: Shard,
        /// Threads (cells and their trials share them; default: the cores this process may use).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Cells done, missing and failed, per shard.
    Status {
        /// The sweep folder.
        dir: PathBuf,
        /// Shards to report (default: the last `ivf sweep slurm`'s tasks, else 1).
        #[arg(long)]
        shards: Option<usize>,
        /// JSON: cells, done, missing, failed (with messages), broken, shards.
        #[arg(long)]
        json: bool,
    },
    /// Every cell's rows in one table, OUT/sweep.csv (written whole).
    Merge {
        /// The sweep folder.
        dir: PathBuf,
        /// Output folder (default DIR/merged; an earlier merge there is replaced).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Merge the complete cells and list the missing ones instead of refusing.
        #[arg(long)]
        partial: bool,
        /// Merge timing cells measured on different CPU models into one table.
        #[arg(long)]
        mix_hosts: bool,
    },
    /// The paper's claims (the base experiment's `[[claims]]`) judged on every cell of the
    /// sweeps, subjects as the unit: supported or contradicted only when every cell says so,
    /// else not robust. Writes OUT/verdicts.csv and OUT/verdicts.md (whole); prints the summary.
    Verdicts {
        /// The sweep folders (run, complete).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Significance level of each cell's test.
        #[arg(long, default_value_t = ivf_results::report::CLAIM_ALPHA)]
        alpha: f64,
        /// Judge the complete cells of a sweep that has missing ones.
        #[arg(long)]
        partial: bool,
        /// Replace an earlier verdicts output of ours in OUT.
        #[arg(long)]
        force: bool,
    },
    /// Write DIR/sweep.sbatch, a job array of one task per shard (and submit it).
    Slurm {
        /// The sweep folder (on a file system the nodes share, as this binary).
        dir: PathBuf,
        /// Tasks of the array (= shards).
        #[arg(long)]
        tasks: usize,
        /// SLURM partition.
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task (SLURM syntax, e.g. 2:00:00).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task (the run's threads).
        #[arg(long, default_value_t = 1)]
        cpus_per_task: usize,
        /// Memory per task (SLURM syntax, e.g. 4G).
        #[arg(long)]
        mem: Option<String>,
        /// At most this many tasks at once.
        #[arg(long)]
        max_parallel: Option<usize>,
        /// Only the shards that still have missing cells (recovery).
        #[arg(long)]
        missing: bool,
        /// Submit with `sbatch --parsable`; the job id is the last line printed.
        #[arg(long)]
        submit: bool,
    },
}

/// Run `ivf sweep`; the text to print and whether every cell it ran succeeded.
pub fn run(args: &SweepArgs) -> Result<(String, bool), Error> {
    match &args.command {
        SweepCommand::Plan {
            file,
            out,
            allow_large,
        } => {
            let (s, text) = Sweep::load(file)?;
            let cells = s.cells(*allow_large)?;
            let plan = Plan::new(&s, &text, &file.display().to_string(), cells);
            let n = plan.cells.len();
            let msg = if plan.write(out)? {
                format!("planned {n} cells into {}", out.display())
            } else {
                format!(
                    "{} holds this plan already ({n} cells); nothing was changed",
                    out.display()
                )
            };
            Ok((msg, true))
        }
        SweepCommand::Run {
            dir,
            shard,
            threads,
        } => {
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            ivf_results::error::check_count("threads", threads as u64, 1, 1024)?;
            let r = run::run_shard(dir, *shard, threads, &|id, r| match r {
                Ok(sweep::cell::Ran::Now(s)) => eprintln!("cell {id}: done in {s:.2} s"),
                Ok(sweep::cell::Ran::Elsewhere) => {
                    eprintln!("cell {id}: taken by another run (its result is that run's)")
                }
                Err(e) => eprintln!("cell {id}: failed: {e}"),
            })?;
            let ok = r.failed.is_empty();
            Ok((r.text(*shard)?, ok))
        }
        SweepCommand::Status { dir, shards, json } => {
            let n = match shards {
                Some(n) => {
                    ivf_results::error::check_count(
                        "shards",
                        *n as u64,
                        1,
                        sweep::shard::MAX_SHARDS as u64,
                    )?;
                    *n
                }
                None => slurm::recorded_shards(dir)?,
            };
            let s = Status::of(dir, n)?;
            if *json {
                return Ok((
                    serde_json::to_string_pretty(&s).expect("a status serialises"),
                    true,
                ));
            }
            Ok((s.text(dir, n), true))
        }
        SweepCommand::Merge {
            dir,
            out,
            partial,
            mix_hosts,
        } => {
            let out = out.clone().unwrap_or_else(|| dir.join("merged"));
            let m = merge::merge(dir, &out, *partial, *mix_hosts)?;
            Ok((m.text(&out), true))
        }
        SweepCommand::Verdicts {
            dirs,
            out,
            alpha,
            partial,
            force,
        } => {
            let w = sweep::verdict::write(dirs, out, *alpha, *partial, *force)?;
            Ok((w.text(out), true))
        }
        SweepCommand::Slurm {
            dir,
            tasks,
            partition,
            time,
            cpus_per_task,
            mem,
            max_parallel,
            missing,
            submit,
        } => {
            let abs = |p: &PathBuf| std::fs::canonicalize(p).map_err(|e| Error::io("read", p, e));
            let dir = abs(dir)?;
            let binary = std::env::current_exe()
                .map_err(|e| Error::io("find", std::path::Path::new("ivf"), e))?;
            let o = slurm::ArrayOptions {
                tasks: *tasks,
                partition: partition.clone(),
                time: time.clone(),
                cpus_per_task: *cpus_per_task,
                mem: mem.clone(),
                max_parallel: *max_parallel,
                missing: *missing,
            };
            let Some(script) = slurm::script(&dir, &binary, &o)? else {
                return Ok(("no shard has missing cells; nothing to submit".into(), true));
            };
            let path = slurm::write(&dir, &script, *tasks)?;
            let mut text = format!("wrote {}", path.display());
            if *submit {
                let id = slurm::submit(&path)?;
                text += &format!("\nsubmitted job array {id}\n{id}");
            }
            Ok((text, true))
        }
    }
}
