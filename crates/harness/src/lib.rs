//! The I-VF workbench's measuring instruments, apart from the `ivf` binary that drives them:
//! outputs written whole under one policy ([`output`]), errors by cause ([`Error`]: input or
//! I/O), and the provenance of every result ([`provenance`]).

pub mod error;
pub mod output;
pub mod provenance;

pub use error::{Error, Result};
pub use output::{OutputDir, OutputOptions, Provenance};
