//! The closed loop allocates at set-up only: a trial three times as long makes the same number
//! of allocations.
use ivf_control::{Backend, Scheme};
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_sim::trial::{run_trial, TrialSetup};
use ivf_sim::Experiment;
use ivf_testkit::alloc::{count_allocations, CountingAllocator};
use rand::SeedableRng;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn trial_steps_do_not_allocate() {
    let robot = kuka_lbr_med7_r800();
    let e = Experiment::load("exp2", &robot).unwrap();
    let subject = ivf_sim::runner::subjects(&e)[0];
    for scheme in [Scheme::Ivf, Scheme::Svf, Scheme::Adm] {
        let count = |timeout_s: f64| {
            let setup = TrialSetup {
                timeout_s,
                success: (0.005, 0.1),
                ..e.trial_setup(
                    &robot,
                    scheme,
                    Backend::QP_GOLDFARB_IDNANI,
                    ivf_sim::Record::Metrics,
                )
            };
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            let (r, n) =
                count_allocations(|| run_trial(&robot, &setup, subject, (0, 0), &mut rng).unwrap());
            assert!(
                r.metrics.timed_out,
                "the trial must run to its time-out for this test"
            );
            n
        };
        assert_eq!(count(1.0), count(3.0), "{}", scheme.name());
    }
}
