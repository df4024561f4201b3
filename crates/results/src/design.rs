//! What the summaries of a run need of its experiment: its name and size, its schemes, its
//! time-out, the paper's claims and statements, and a description of its settings. The
//! simulator's experiment gives it (`ivf_sim::Experiment::design`); this crate reads no
//! experiment file.

use crate::claim::Claim;
use ivf_control::Scheme;
use serde::{Deserialize, Serialize};

/// The design of one run, as the summary text and `summary.json` describe it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// Experiment name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Subjects.
    pub subjects: usize,
    /// Trials per subject and scheme.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// Schemes, in the order the tables show them.
    pub schemes: Vec<Scheme>,
    /// Time-out of a trial (s): where a censored time is capped.
    pub timeout_s: f64,
    /// The paper's claims, as tests on the rows.
    pub claims: Vec<Claim>,
    /// The paper's statements the summary quotes.
    pub paper: Vec<String>,
    /// The settings in a few lines of text, printed under the summary's title.
    pub settings: Vec<String>,
}
