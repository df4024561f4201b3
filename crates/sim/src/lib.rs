//! Closed-loop I-VF simulation on the KUKA model: a kinematic robot at `T = 1 ms` ([`plant`])
//! driven by the controller of `ivf-control`, simulated operators ([`operator`], documented in
//! `docs/operator-model.md`), trials ([`trial`]) with their [`metrics`] and [`recording`],
//! experiments as data ([`experiment`]) with the paper's [`claim`]s as the file states them, a
//! deterministic parallel runner ([`runner`]) and the descriptive statistics the trial metrics
//! use ([`stats`]). What the rows say (statistics, paired tables, claims judged) is
//! `ivf-results`'.
//!
//! The paper ran human subjects on a real robot; this runs simulated operators, and its figures
//! are those of the model, not of people.

pub mod claim;
pub mod experiment;
pub mod invalid;
pub mod metrics;
pub mod operator;
pub mod plant;
pub mod provenance;
pub mod recording;
pub mod runner;
pub mod stats;
pub mod trial;

pub use experiment::{Experiment, ExperimentError, Invalid};
pub use operator::{Population, Subject};
pub use runner::run_experiment;
pub use trial::{run_trial, Record, StepTiming, TrialMetrics, TrialResult, TrialSetup};
