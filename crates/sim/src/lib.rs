//! Closed-loop I-VF simulation on the KUKA model: a kinematic robot at `T = 1 ms`, the four
//! guidance schemes of the paper ([`scheme`]), simulated operators ([`operator`], documented in
//! `docs/operator-model.md`), trials with their metrics ([`trial`]), experiments as data
//! ([`experiment`]) and a deterministic parallel runner ([`runner`]).
//!
//! The paper ran human subjects on a real robot; this runs simulated operators, and its figures
//! are those of the model, not of people.

pub mod experiment;
pub mod operator;
pub mod runner;
pub mod scheme;
pub mod trial;

pub use experiment::{Experiment, ExperimentError};
pub use operator::{Population, Subject};
pub use runner::run_experiment;
pub use scheme::Scheme;
pub use trial::{run_trial, StepTiming, TrialMetrics, TrialResult, TrialSetup};
