//! Closed-loop properties: the cone holds under the QP back-ends, no contact no motion, the same
//! seed gives the same rows whatever the thread count, and every scheme reaches the target when
//! the operator is noise-free.

use ivf_control::{Backend, ControlSettings, Controller, SafetySettings, Scheme, SvfMode};
use ivf_guidance::GuidanceParams;
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_sim::operator::Subject;
use ivf_sim::trial::{run_trial, TrialSetup};
use ivf_sim::{run_experiment, Experiment};
use nalgebra::Vector3;
use rand::SeedableRng;

/// Stated tolerance: a simulated trial leaves the fixture-created cone by at most this (mm).
/// What remains is the discretisation of one control step at the boundary.
const CONE_TOLERANCE_MM: f64 = 0.5;

fn setup(e: &Experiment, scheme: Scheme, backend: Backend) -> TrialSetup {
    e.trial_setup(
        &kuka_lbr_med7_r800(),
        scheme,
        backend,
        ivf_sim::Record::Metrics,
    )
}

#[test]
fn the_cone_holds_under_every_qp_backend() {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load("exp2", &robot).unwrap();
    e.subjects = 2;
    e.trials = 1;
    let backends = [
        Backend::QP_GOLDFARB_IDNANI,
        Backend::QP_CLARABEL,
        Backend::QP_OSQP,
    ];
    for backend in backends.into_iter().filter(|b| b.available()) {
        for scheme in [Scheme::Ivf, Scheme::Vf] {
            for (s, subject) in ivf_sim::runner::subjects(&e).into_iter().enumerate() {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s as u64);
                let r = run_trial(
                    &robot,
                    &setup(&e, scheme, backend),
                    subject,
                    (s, 0),
                    &mut rng,
                )
                .unwrap();
                let m = &r.metrics;
                assert!(
                    m.max_cone_violation_mm <= CONE_TOLERANCE_MM,
                    "{} {} subject {s}: left the cone by {} mm",
                    backend,
                    scheme,
                    m.max_cone_violation_mm
                );
                // ADMM at eps 1e-9 occasionally stops short (max iterations or inaccurate); the
                // step then commands zero velocity. Our dense solver and Clarabel never fail here.
                let allowed = if backend == Backend::QP_OSQP {
                    m.timing.steps as u64 / 1000
                } else {
                    0
                };
                assert!(
                    m.solver_failures <= allowed,
                    "{} {}: {} solver failures in {} steps",
                    backend,
                    scheme,
                    m.solver_failures,
                    m.timing.steps
                );
            }
        }
    }
}

#[test]
fn no_contact_no_motion_in_closed_loop() {
    let robot = kuka_lbr_med7_r800();
    let e = Experiment::load("exp2", &robot).unwrap();
    let target = e.target_pose(&robot);
    for scheme in [Scheme::Ivf, Scheme::Svf, Scheme::Vf, Scheme::Adm] {
        for backend in [Backend::CLASSICAL, Backend::QP_GOLDFARB_IDNANI] {
            let mut q = e.q0();
            let c = Controller::for_fixture(
                &robot,
                GuidanceParams::default(),
                &ivf_control::start_pose(&robot, &q).translation,
                target,
                scheme,
                backend,
                // Without the controller's hold, so that the back-ends themselves are checked.
                ControlSettings {
                    safety: SafetySettings {
                        hold_without_contact: false,
                        ..Default::default()
                    },
                    ..Default::default()
                },
            )
            .unwrap();
            let mut ws = c.workspace();
            let zero = Vector3::zeros();
            for _ in 0..2000 {
                q += c
                    .step(&mut ws, &q, &zero, &zero, SvfMode::Translate)
                    .unwrap()
                    .qdot
                    * 1e-3;
            }
            assert!(
                (q - e.q0()).amax() < 1e-12,
                "{scheme} {backend}: moved by {}",
                (q - e.q0()).amax()
            );
        }
    }
}

/// The rows of every trial of `e` on `robot` (qp-goldfarb-idnani, metrics only).
fn rows_of(e: &Experiment, robot: &ivf_kinematics::Robot7) -> Vec<ivf_results::TrialRow> {
    run_experiment(
        e,
        robot,
        Backend::QP_GOLDFARB_IDNANI,
        ivf_sim::Record::Metrics,
        &|| {},
    )
    .unwrap()
    .into_iter()
    .map(|r| r.metrics)
    .collect()
}

#[test]
fn same_seed_same_rows_whatever_the_thread_count() {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load("exp1", &robot).unwrap();
    e.subjects = 3;
    e.trials = 2;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| rows_of(&e, &robot))
    };
    // Compute times are wall clock: the only columns allowed to differ (they are not in the
    // CSV). The rows are compared as written (NaN, undefined, is equal to itself there).
    let written = |v: &[ivf_results::TrialRow]| {
        let mut w = csv::Writer::from_writer(Vec::new());
        v.iter().for_each(|m| w.serialize(m).unwrap());
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.len(), 24);
    assert_eq!(written(&one), written(&two));
    // And the subjects differ from each other (the seed is used).
    assert_ne!(one[0].time_s, one[2].time_s);
}

#[test]
fn every_scheme_reaches_the_target_without_noise() {
    let robot = kuka_lbr_med7_r800();
    let e = Experiment::load("exp2", &robot).unwrap();
    let quiet = e.operator.noise_free();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut subject = Subject::draw(&quiet, &mut rng);
    // The population's mean subject.
    subject.reaction_delay = quiet.reaction_delay.mean;
    subject.muscle_lag = quiet.muscle_lag.mean;
    subject.max_force = quiet.max_force.mean;
    subject.push_gain = quiet.push_gain.mean;
    subject.twist_gain = quiet.twist_gain.mean;
    for scheme in [Scheme::Ivf, Scheme::Svf, Scheme::Vf, Scheme::Adm] {
        let r = run_trial(
            &robot,
            &setup(&e, scheme, Backend::QP_GOLDFARB_IDNANI),
            subject,
            (0, 0),
            &mut rng,
        )
        .unwrap();
        let m = &r.metrics;
        assert!(m.success, "{scheme}: {m:?}");
    }
}

#[test]
fn reordering_the_schemes_leaves_every_schemes_rows_unchanged() {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load("exp2", &robot).unwrap();
    e.subjects = 2;
    e.trials = 1;
    let rows = |schemes: Vec<Scheme>| {
        let mut e = e.clone();
        e.schemes = schemes;
        run_experiment(
            &e,
            &robot,
            Backend::QP_GOLDFARB_IDNANI,
            ivf_sim::Record::Metrics,
            &|| {},
        )
        .unwrap()
        .into_iter()
        .map(|r| ivf_results::TrialRow {
            timing: Default::default(),
            ..r.metrics
        })
        .collect::<Vec<_>>()
    };
    let a = rows(vec![Scheme::Ivf, Scheme::Vf, Scheme::Adm]);
    let b = rows(vec![Scheme::Vf, Scheme::Adm, Scheme::Ivf]);
    for scheme in [Scheme::Ivf, Scheme::Vf, Scheme::Adm] {
        // Compared as text: NaN (Adm's cone violation) is not equal to itself.
        let of = |v: &[ivf_results::TrialRow]| {
            let rows: Vec<_> = v.iter().filter(|m| m.scheme == scheme).collect();
            format!("{rows:?}")
        };
        assert_eq!(of(&a), of(&b), "{scheme}");
    }
    // Paired: the same (subject, trial) has the same seed in every scheme.
    let seeds = |s: Scheme| {
        a.iter()
            .filter(|m| m.scheme == s)
            .map(|m| m.seed)
            .collect::<Vec<_>>()
    };
    assert_eq!(seeds(Scheme::Ivf), seeds(Scheme::Vf));
}

#[test]
fn svf_arrives_with_the_whole_rotation_still_to_do() {
    // S-VF translates first, with rotation off: at progress 0.9 the rotation still to do is the
    // experiment's whole rotation, whatever the operator did (up to the drift of integrating
    // q += qdot T at first order: 2e-4 deg over the path). I-VF has rotated on the way.
    let robot = kuka_lbr_med7_r800();
    let e = Experiment::load("exp1", &robot).unwrap();
    let subject = ivf_sim::runner::subjects(&e)[0];
    let run = |scheme| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        run_trial(
            &robot,
            &setup(&e, scheme, Backend::QP_GOLDFARB_IDNANI),
            subject,
            (0, 0),
            &mut rng,
        )
        .unwrap()
        .metrics
    };
    let svf = run(Scheme::Svf);
    assert!(
        (svf.rotation_to_do_at_90_deg - e.target.rotation_deg).abs() < 1e-2,
        "{}",
        svf.rotation_to_do_at_90_deg
    );
    let ivf = run(Scheme::Ivf);
    assert!(
        ivf.rotation_to_do_at_90_deg < e.target.rotation_deg - 10.0,
        "{ivf:?}"
    );
    assert!(svf.effort_force_ns > 0.0 && ivf.effort_torque_nms > 0.0);
    assert_eq!((svf.infeasible_steps, ivf.infeasible_steps), (0, 0));
}

#[test]
fn without_the_beta_term_the_contact_phase_ends_by_its_criterion_at_once() {
    // The contact phase ends on the robot's own motion, not on the TCP motion the gentle push
    // causes: with the beta term off the robot makes none, so every trial ends the phase by its
    // criterion within 0.5 s, for gentle forces up to the population's mean + 3 sd.
    let robot = kuka_lbr_med7_r800();
    for name in ["exp1", "exp2"] {
        let mut e = Experiment::load(name, &robot).unwrap();
        e.subjects = 4;
        let g = e.operator.gentle_force;
        for level in [g.mean, g.mean + 1.5 * g.sd, g.mean + 3.0 * g.sd] {
            e.operator.gentle_force = ivf_sim::operator::Spread {
                mean: level,
                sd: 0.0,
            };
            let mut s = setup(&e, Scheme::IvfNobeta, Backend::QP_GOLDFARB_IDNANI);
            // Only the contact phase matters here.
            s.timeout_s = 1.0;
            for (k, subject) in ivf_sim::runner::subjects(&e).into_iter().enumerate() {
                assert_eq!(subject.gentle_force, level.min(subject.max_force));
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(k as u64);
                let m = run_trial(&robot, &s, subject, (k, 0), &mut rng)
                    .unwrap()
                    .metrics;
                assert!(
                    m.contact_phase_s > 0.0 && m.contact_phase_s <= 0.5 && !m.contact_timed_out,
                    "{name}, gentle force {level} N, subject {k}: contact phase {} s (timed out: {})",
                    m.contact_phase_s,
                    m.contact_timed_out
                );
            }
        }
    }
}

#[test]
fn the_wait_matched_arm_waits_exactly_as_long_as_its_ivf_partner() {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load("exp2", &robot).unwrap();
    e.schemes = vec![Scheme::IvfNobetaWait, Scheme::Ivf, Scheme::IvfNobeta];
    e.claims.clear();
    (e.subjects, e.trials, e.timeout_s) = (2, 2, 20.0);
    e.validate(&robot).unwrap();
    let rows = rows_of(&e, &robot);
    // In the order the schemes are listed.
    assert_eq!(rows.len(), 12);
    assert!(rows[..4].iter().all(|m| m.scheme == Scheme::IvfNobetaWait));
    let of = |sc: Scheme, s: usize, t: usize| {
        rows.iter()
            .find(|m| m.scheme == sc && (m.subject, m.trial) == (s, t))
            .unwrap()
    };
    for (s, t) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
        let (wait, ivf, nobeta) = (
            of(Scheme::IvfNobetaWait, s, t),
            of(Scheme::Ivf, s, t),
            of(Scheme::IvfNobeta, s, t),
        );
        assert_eq!(
            wait.contact_phase_s, ivf.contact_phase_s,
            "subject {s} trial {t}"
        );
        assert!(!wait.contact_timed_out);
        // The plain beta-off arm ends its contact at once (nothing moves the robot by itself).
        assert!(
            nobeta.contact_phase_s < ivf.contact_phase_s,
            "{}",
            nobeta.contact_phase_s
        );
        assert_eq!(wait.seed, ivf.seed);
    }
    // Without I-VF among the schemes there is no partner to wait for.
    e.schemes = vec![Scheme::IvfNobetaWait];
    let err = e.validate(&robot).unwrap_err().to_string();
    assert!(err.contains("expected ivf among the schemes"), "{err}");
}
