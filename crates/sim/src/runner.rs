//! Run an experiment: every (scheme, subject, trial) in parallel (rayon), deterministic for a
//! seed whatever the thread count: each trial's randomness comes from its own seed, which depends
//! on the subject and the trial only (common random numbers across schemes).

use crate::experiment::Experiment;
use crate::operator::Subject;
use crate::trial::Record;
use crate::trial::{run_trial, TrialResult, TrialSetup};
use ivf_control::{Backend, ControlError, Scheme};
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
/// Results are ordered by scheme (as listed), subject, trial. A wait-matched arm
/// (`ivf-nobeta-wait`) runs after the others, each trial with its I-VF partner's contact phase.
pub fn run_experiment(
    e: &Experiment,
    robot: &Robot7,
    backend: Backend,
    record: Record,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TrialResult>, ControlError> {
    let people = subjects(e);
    let jobs = |wait: bool| {
        let mut jobs = Vec::new();
        for scheme in e.schemes.iter().filter(|s| s.waits_as_ivf() == wait) {
            for s in 0..e.subjects {
                for t in 0..e.trials {
                    jobs.push((*scheme, s, t));
                }
            }
        }
        jobs
    };
    let run = |(scheme, s, t): (Scheme, usize, usize), contact: Option<f64>| {
        let setup = TrialSetup {
            contact_duration: contact,
            ..e.trial_setup(robot, scheme, backend, record)
        };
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
    };
    let first: Vec<TrialResult> = jobs(false)
        .par_iter()
        .map(|&job| run(job, None))
        .collect::<Result<_, _>>()?;
    // The partner of a wait-matched trial: I-VF's trial of the same subject and trial
    // (checked to be among the schemes when the experiment loaded).
    let partner = |s: usize, t: usize| {
        first
            .iter()
            .find(|r| {
                r.metrics.scheme == Scheme::Ivf && (r.metrics.subject, r.metrics.trial) == (s, t)
            })
            .map(|r| r.metrics.contact_phase_s)
    };
    let waited: Vec<TrialResult> = jobs(true)
        .par_iter()
        .map(|&(scheme, s, t)| run((scheme, s, t), Some(partner(s, t).unwrap_or(0.0))))
        .collect::<Result<_, _>>()?;
    // In the order the schemes are listed.
    let mut all: Vec<TrialResult> = first.into_iter().chain(waited).collect();
    let order = |sc: Scheme| e.schemes.iter().position(|&x| x == sc);
    all.sort_by_key(|r| (order(r.metrics.scheme), r.metrics.subject, r.metrics.trial));
    Ok(all)
}
