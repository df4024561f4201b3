//! Closed-loop I-VF simulation on the KUKA model: a kinematic robot at `T = 1 ms` ([`plant`])
//! driven by the controller of `ivf-control`, simulated operators ([`operator`], documented in
//! `docs/operator-model.md`), trials ([`trial`]) with their [`metrics`] and [`recording`],
//! experiments as data ([`experiment`]) and a deterministic parallel runner ([`runner`]). A
//! trial fills the rows `ivf-results` defines; what the rows say (statistics, paired tables,
//! the paper's claims judged) is `ivf-results`' too.
//!
//! The paper ran human subjects on a real robot; this runs simulated operators, and its figures
//! are those of the model, not of people.

pub mod experiment;
pub mod metrics;
pub mod operator;
pub mod plant;
pub mod recording;
pub mod rows;
pub mod runner;
pub mod trial;

pub use experiment::{Experiment, ExperimentError};
pub use operator::{Population, Subject};
pub use runner::run_experiment;
pub use trial::{run_trial, Record, TrialResult, TrialSetup};
