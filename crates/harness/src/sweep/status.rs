//! `ivf sweep status`: how far a sweep has come, per shard.

use super::cell::{self, CellState};
use super::plan::Plan;
use super::shard::Shard;
use ivf_results::Result;
use serde::Serialize;
use std::path::Path;

/// One shard's progress.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ShardStatus {
    /// Shard index.
    pub shard: usize,
    /// Its cells.
    pub cells: usize,
    /// Complete.
    pub done: usize,
}

/// A failed cell.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Failure {
    /// Cell id.
    pub cell: String,
    /// Its shard.
    pub shard: usize,
    /// The message.
    pub message: String,
}

/// A sweep's progress: counts over all cells, the failures with their messages, the cells
/// whose folders do not match their manifests, and per shard.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Status {
    /// Cells in the plan.
    pub cells: usize,
    /// Complete.
    pub done: usize,
    /// Not complete (failed ones included).
    pub missing: usize,
    /// Missing cells whose last attempt failed.
    pub failed: Vec<Failure>,
    /// Cell folders that do not match their manifest (listed, never touched).
    pub broken: Vec<String>,
    /// Per shard of `shard_count`.
    pub shards: Vec<ShardStatus>,
}

impl Status {
    /// The status of the sweep in `dir` over `n` shards as text: the counts, each shard's,
    /// each failure and each broken cell.
    pub fn text(&self, dir: &Path, n: usize) -> String {
        let mut text = format!(
            "{}: {} cells, {} done, {} missing ({} failed, {} broken)",
            dir.display(),
            self.cells,
            self.done,
            self.missing,
            self.failed.len(),
            self.broken.len()
        );
        for sh in &self.shards {
            text += &format!("\nshard {}/{n}: {}/{} done", sh.shard, sh.done, sh.cells);
        }
        for f in &self.failed {
            text += &format!("\nfailed {} (shard {}): {}", f.cell, f.shard, f.message);
        }
        for b in &self.broken {
            text += &format!("\nbroken: {b}");
        }
        text
    }

    /// The status of the sweep in `dir` over `shard_count` shards.
    pub fn of(dir: &Path, shard_count: usize) -> Result<Self> {
        Ok(Self::of_plan(dir, &Plan::load(dir)?, shard_count))
    }

    /// [`Status::of`] with the plan read already.
    pub fn of_plan(dir: &Path, plan: &Plan, shard_count: usize) -> Self {
        let mut s = Status {
            cells: plan.cells.len(),
            done: 0,
            missing: 0,
            failed: Vec::new(),
            broken: Vec::new(),
            shards: (0..shard_count)
                .map(|shard| ShardStatus {
                    shard,
                    cells: 0,
                    done: 0,
                })
                .collect(),
        };
        for (k, c) in plan.cells.iter().enumerate() {
            let shard = Shard::of(k, shard_count);
            s.shards[shard].cells += 1;
            match cell::state(dir, plan.cell_kind(), c) {
                CellState::Done => {
                    s.done += 1;
                    s.shards[shard].done += 1;
                }
                CellState::Missing(f) => {
                    s.missing += 1;
                    if let Some(message) = f {
                        s.failed.push(Failure {
                            cell: c.id.to_string(),
                            shard,
                            message,
                        });
                    }
                }
                CellState::Broken(why) => {
                    s.missing += 1;
                    s.broken.push(why);
                }
            }
        }
        s
    }

    /// The shards with cells still missing.
    pub fn unfinished_shards(&self) -> Vec<usize> {
        self.shards
            .iter()
            .filter(|s| s.done < s.cells)
            .map(|s| s.shard)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};

    #[test]
    fn status_counts_cells_per_shard_and_lists_the_broken() {
        let p = planned(SMALL);
        let s = Status::of(&p.dir, 2).unwrap();
        assert_eq!((s.cells, s.done, s.missing), (2, 0, 2));
        assert_eq!(s.unfinished_shards(), [0, 1]);
        cell::run(&p.dir, &p.plan, 1, "1/2").unwrap();
        let s = Status::of(&p.dir, 2).unwrap();
        assert_eq!((s.done, s.missing), (1, 1));
        assert_eq!((s.shards[0].done, s.shards[1].done), (0, 1));
        assert_eq!(s.unfinished_shards(), [0]);
        assert!(s
            .text(&p.dir, 2)
            .contains("2 cells, 1 done, 1 missing (0 failed, 0 broken)"));
        let rows = cell::cell_dir(&p.dir, &p.plan.cells[1].id).join(cell::ROWS);
        std::fs::write(rows, "x\n").unwrap();
        let s = Status::of(&p.dir, 2).unwrap();
        assert_eq!((s.done, s.broken.len()), (0, 1));
        assert!(s.text(&p.dir, 2).contains("\nbroken: cells/"));
    }
}
