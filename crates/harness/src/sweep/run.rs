//! `ivf sweep run`: the cells of one shard that are not complete, on a pool of threads.

use super::cell::{self, CellState, Ran};
use super::plan::Plan;
use super::shard::Shard;
use ivf_results::{Error, Result};
use rayon::prelude::*;
use std::path::Path;

/// What a shard's run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Cells of the shard.
    pub cells: usize,
    /// Complete before the run (skipped).
    pub skipped: usize,
    /// Run and written now, with their compute time (s).
    pub ran: Vec<(String, f64)>,
    /// Failed now: id and message (recorded in `failures/`).
    pub failed: Vec<(String, String)>,
    /// Held or completed by another run meanwhile (not this run's to do, not failed).
    pub elsewhere: Vec<String>,
    /// Folders that do not match their manifest: never touched.
    pub broken: Vec<String>,
}

impl RunReport {
    /// The run of `shard` as text: its counts, then each failure. Cell folders that do not
    /// match their manifests make it an input error (they were left untouched).
    pub fn text(&self, shard: Shard) -> Result<String> {
        let mut text = format!(
            "shard {shard}: {} cells, {} complete before, {} run now, {} failed",
            self.cells,
            self.skipped,
            self.ran.len(),
            self.failed.len()
        );
        if !self.elsewhere.is_empty() {
            text += &format!(", {} taken by another run", self.elsewhere.len());
        }
        if self.skipped == self.cells && self.broken.is_empty() {
            text += "; nothing to do";
        }
        for (id, e) in &self.failed {
            text += &format!("\nfailed {id}: {e}");
        }
        if !self.broken.is_empty() {
            return Err(Error::input(format!(
                "{text}\n{} cell folders do not match their manifests (left untouched):\n{}",
                self.broken.len(),
                self.broken.join("\n")
            )));
        }
        Ok(text)
    }
}

/// Run the missing cells of `shard` of the plan in `dir` with `threads` threads (cells and
/// their trials share the pool); `progress` gets each finished cell's id and outcome.
pub fn run_shard(
    dir: &Path,
    shard: Shard,
    threads: usize,
    progress: &(dyn Fn(&str, &Result<Ran>) + Sync),
) -> Result<RunReport> {
    let plan = Plan::load(dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::input(format!("--threads {threads}: {e}")))?;
    let mut report = RunReport::default();
    let mut todo = Vec::new();
    for k in (0..plan.cells.len()).filter(|&k| shard.owns(k)) {
        report.cells += 1;
        match cell::state(dir, plan.cell_kind(), &plan.cells[k]) {
            CellState::Done => {
                cell::clear_stale_failure(dir, &plan.cells[k])?;
                report.skipped += 1
            }
            CellState::Missing(_) => todo.push(k),
            CellState::Broken(why) => report.broken.push(why),
        }
    }
    let label = shard.to_string();
    let outcomes: Vec<(usize, Result<Ran>)> = pool.install(|| {
        todo.par_iter()
            .map(|&k| {
                let r = cell::run(dir, &plan, k, &label);
                progress(&plan.cells[k].id, &r);
                (k, r)
            })
            .collect()
    });
    for (k, r) in outcomes {
        let id = plan.cells[k].id.to_string();
        match r {
            Ok(Ran::Now(wall)) => report.ran.push((id, wall)),
            Ok(Ran::Elsewhere) => report.elsewhere.push(id),
            Err(e) => report.failed.push((id, e.to_string())),
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};

    #[test]
    fn a_shard_runs_its_cells_once_and_a_rerun_skips_them() {
        let p = planned(SMALL);
        let shard: Shard = "0/2".parse().unwrap();
        let r = run_shard(&p.dir, shard, 1, &|_, _| {}).unwrap();
        assert_eq!((r.cells, r.skipped, r.ran.len()), (1, 0, 1));
        assert_eq!(r.ran[0].0, p.plan.cells[0].id.as_str());
        assert!(r.failed.is_empty() && r.broken.is_empty());
        assert!(r
            .text(shard)
            .unwrap()
            .starts_with("shard 0/2: 1 cells, 0 complete before, 1 run now"));
        let again = run_shard(&p.dir, shard, 1, &|_, _| {}).unwrap();
        assert_eq!((again.skipped, again.ran.len()), (1, 0));
        assert!(again.text(shard).unwrap().ends_with("; nothing to do"));
    }
}
