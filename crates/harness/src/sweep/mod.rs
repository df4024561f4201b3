//! Parameter sweeps that scale out: a grid of experiment runs (cells) planned once, run by
//! shards on one machine or as a SLURM job array, and merged into one table.
//!
//! - [`spec`]: the sweep file and its cells;
//! - [`plan`]: `plan.json`, the cells with their stable ids;
//! - [`shard`]: which cells a shard runs (cell `k` in shard `k mod N`);
//! - [`cell_id`]: a cell's id, checked wherever it is read;
//! - [`cell`]: one cell on disk, written whole;
//! - [`run`], [`status`], [`merge`] (with its [`summary`]): the commands' work;
//! - [`slurm`]: the job array;
//! - [`verdict`]: the paper's claims judged on every cell, pooled per level, and labelled across levels.
//!
//! Every cell is deterministic (its rows depend on its experiment and seed only), idempotent (a
//! complete cell is skipped) and mergeable (the merge reads cells in plan order), so shards may
//! run anywhere, in any order, any number of times.

pub mod cell;
pub mod cell_id;
#[cfg(test)]
mod fixture;
pub mod merge;
pub mod plan;
pub mod run;
pub mod shard;
pub mod slurm;
pub mod spec;
pub mod status;
pub mod summary;
pub mod verdict;

pub use cell_id::CellId;
pub use plan::Plan;
pub use shard::Shard;
pub use spec::Sweep;
pub use status::Status;
