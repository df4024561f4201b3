//! The metrics of a trial, one accumulator per family: [`beta`] (eq. 8 along the trial),
//! [`work`] (path, energy, effort), [`counts`] (steps shaped by failures and limits),
//! [`geometry`] (cone violation, rotation still to do) and [`timing`] (compute time). Each is allocated at
//! set-up and updated per step without allocating.

pub mod beta;
pub mod counts;
pub mod geometry;
pub mod timing;
pub mod work;

pub use beta::{approach_beta, beta_profile, ApproachBeta, BetaSummary, BetaTrack};
pub use counts::StepCounts;
pub use geometry::{ConeViolation, RotationToDo, PROGRESS_MARKS};
pub use timing::StepTimes;
pub use work::{TaskPhase, Work};
