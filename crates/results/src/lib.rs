//! The results of the I-VF workbench as a contract: the rows a run writes ([`row`], [`rows`]),
//! the metrics by name ([`metric`]), the statistics with subjects as the unit ([`stats`]),
//! paired comparisons ([`paired`]), survival of censored times ([`survival`]), the paper's
//! claims as an experiment states them and as they are judged on the rows ([`claim`]), the
//! summary tables ([`report`]) and the summary as data ([`summary`], `summary.json`); and how
//! every command writes: one output policy ([`output`]: a folder whole or not at all), errors
//! by cause ([`error`]), the provenance of every result ([`provenance`]) and the layout of a
//! results folder ([`layout`]).
//!
//! It sits below the simulator, which fills its rows, and below the harness and the figures,
//! which write and read them: a reader of results needs nothing that simulates.

pub mod claim;
pub mod design;
pub mod error;
#[cfg(test)]
mod fixture;
pub mod invalid;
pub mod layout;
pub mod manifest;
pub mod metric;
pub mod output;
pub mod paired;
pub mod provenance;
pub mod report;
pub mod row;
pub mod rows;
pub mod run;
pub mod stats;
pub mod summary;
pub mod survival;

pub use design::Design;
pub use error::{Error, Result};
pub use invalid::Invalid;
pub use metric::Metric;
pub use output::{OutputDir, OutputOptions, Provenance};
pub use row::{StepTiming, TrajectoryRow, TrialRow};
pub use summary::Summary;
