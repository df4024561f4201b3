//! The error of a value out of range in an experiment or its operator population (at the
//! bottom of the crate: both modules use it).

/// A field of an experiment out of range or malformed; the message names the field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Invalid(pub String);
