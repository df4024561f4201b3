//! Run an experiment: every (scheme, subject, trial) in parallel (rayon), deterministic for a
//! seed whatever the thread count: each trial's randomness comes from its own seed, which depends
//! on the subject and the trial only (common random numbers across schemes).

use crate::experiment::Experiment;
use crate::operator::Subject;
use crate::trial::Record;
use crate::trial::{run_trial, TrialResult};
use ivf_control::{Backend, ControlError};
use ivf_kinematics::Robot7;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// A seed for `(experiment seed, stream, a, b)`: SplitMix64 of the combination.
pub fn derive_seed(seed: u64, stream: u64, a: u64, b: u64) -> u64 {
    let mut z = seed
        ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ a.wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ b.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The noise seed of trial `t` of subject `s`, the same for every scheme.
pub fn trial_seed(e: &Experiment, s: usize, t: usize) -> u64 {
    derive_seed(e.seed, 2, s as u64, t as u64)
}

/// The subjects of an experiment (the same people for every scheme and trial).
pub fn subjects(e: &Experiment) -> Vec<Subject> {
    (0..e.subjects)
        .map(|s| {
            Subject::draw(
                &e.operator,
                &mut ChaCha8Rng::seed_from_u64(derive_seed(e.seed, 1, s as u64, 0)),
            )
        })
        .collect()
}

/// Run every trial of `e` with `backend`; `progress` is called once per finished trial.
/// Results are ordered by scheme (as listed), subject, trial.
pub fn run_experiment(
    e: &Experiment,
    robot: &Robot7,
    backend: Backend,
    record: Record,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TrialResult>, ControlError> {
    let people = subjects(e);
    let mut jobs = Vec::new();
    for scheme in &e.schemes {
        for s in 0..e.subjects {
            for t in 0..e.trials {
                jobs.push((*scheme, s, t));
            }
        }
    }
    jobs.par_iter()
        .map(|&(scheme, s, t)| {
            let setup = e.trial_setup(robot, scheme, backend, record);
            // Common random numbers: the seed depends on (subject, trial) only, so every scheme
            // meets the same operator with the same noise, whatever the order of the schemes.
            let seed = trial_seed(e, s, t);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let r = run_trial(robot, &setup, people[s], (s, t), &mut rng).map(|mut r| {
                r.metrics.seed = seed;
                r
            });
            progress();
            r
        })
        .collect()
}
