//! The I-VF workbench's measuring instruments, apart from the `ivf` binary that drives them:
//! the workloads ([`states`]), fault injection ([`stress`]), outputs written whole under one
//! policy ([`output`]), errors by cause ([`Error`]: input or I/O), and the provenance of every
//! result ([`provenance`]).

pub mod bench_problems;
pub mod error;
pub mod experiment;
pub mod export;
pub mod json;
pub mod latency;
pub mod latency_run;
pub mod output;
pub mod provenance;
pub mod results;
pub mod states;
pub mod stress;
pub mod sweep;

pub use error::{Error, Result};
pub use output::{OutputDir, OutputOptions, Provenance};
