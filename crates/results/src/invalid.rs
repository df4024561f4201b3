//! The error of a value out of range: in an experiment, its operator population, a claim or a
//! rows file read back.

/// A field out of range or malformed; the message names the field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Invalid(pub String);
