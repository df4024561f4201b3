//! The results of the I-VF workbench: what a run's rows say. The metrics by name
//! ([`metric`]), the statistics with subjects as the unit ([`stats`]), paired comparisons
//! ([`paired`]), the summary tables ([`report`]), the side files' rows ([`rows`]) with the summary as data
//! ([`summary`], `summary.json`), survival of censored times ([`survival`]) and the paper's
//! claims judged on the rows ([`claim`]).
//!
//! It sits after the simulator (which produces the rows and only simulates) and before the
//! harness (which runs experiments and sweeps and writes their folders).

pub mod claim;
pub mod metric;
pub mod paired;
pub mod report;
pub mod rows;
pub mod stats;
pub mod summary;
pub mod survival;

pub use metric::Metric;
pub use summary::Summary;
