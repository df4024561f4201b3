//! Golden outcomes: what the scheme is for, pinned. The beta term turns the TCP toward
//! beta = 90 deg at every step, on every back-end and with both sign rules; in closed loop I-VF
//! holds beta near 90 deg on the approach where VF does not; and the paper's experiments at a
//! fixed seed reproduce a committed snapshot of their rows.
//!
//! Refresh the snapshot when a change is meant to move the results (and say so in its commit):
//! `IVF_UPDATE_SNAPSHOTS=1 cargo test -p ivf-sim --test golden`.

use ivf_control::{Backend, Controller, Scheme, SvfMode};
use ivf_guidance::beta;
use ivf_ik::BetaRule;
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData};
use ivf_results::TrialRow;
use ivf_sim::{run_experiment, Experiment, Record};
use nalgebra::Vector3;

/// Relative tolerance of the snapshot's numbers (bit-for-bit on this machine kind; the slack
/// is for other CPUs' libm and FMA contraction).
const SNAPSHOT_RTOL: f64 = 1e-6;

/// d beta / dt (rad/s) along a step's `qdot`, through the analytic gradient at `q`.
fn beta_rate(
    robot: &ivf_kinematics::Robot7,
    q: &ivf_kinematics::Q7,
    qdot: &ivf_kinematics::Q7,
    target: &ivf_guidance::Target,
) -> (f64, f64) {
    let mut kin = KinematicsData::new(robot);
    robot.fk_jacobian(q, &mut kin);
    let g = beta::gradient_analytic(&kin.tcp, &kin.jacobian, target).unwrap();
    (g.beta, g.grad.dot(qdot))
}

#[test]
fn a_step_turns_beta_toward_90_on_every_backend_with_both_rules() {
    let robot = kuka_lbr_med7_r800();
    for beta0 in [40.0, 60.0, 120.0, 140.0] {
        let mut e = Experiment::load("exp2", &robot).unwrap();
        e.target.beta0_deg = beta0;
        let target = e.target_pose(&robot);
        let q0 = e.q0();
        let start = ivf_control::start_pose(&robot, &q0);
        // The operator pushes toward the target.
        let push = (target.position - start.translation).normalize() * 5.0;
        for backend in Backend::ALL.into_iter().filter(|b| b.available()) {
            for rule in [BetaRule::BangBang, BetaRule::Smooth] {
                let mut control = e.control();
                control.beta.rule = rule;
                let step = |scheme| {
                    let c = Controller::for_fixture(
                        &robot,
                        e.guidance.clone(),
                        &start.translation,
                        target,
                        scheme,
                        backend,
                        control.clone(),
                    )
                    .unwrap();
                    c.step(
                        &mut c.workspace(),
                        &q0,
                        &push,
                        &Vector3::zeros(),
                        SvfMode::Translate,
                    )
                    .unwrap()
                };
                let (ivf, vf) = (step(Scheme::Ivf), step(Scheme::Vf));
                assert_eq!(
                    ivf.diagnostics.beta_term,
                    ivf_ik::BetaTermState::Active,
                    "{backend} {rule}"
                );
                let (b, with_term) = beta_rate(&robot, &q0, &ivf.qdot, &target);
                let (_, without) = beta_rate(&robot, &q0, &vf.qdot, &target);
                assert!(
                    (b.to_degrees() - beta0).abs() < 1.0,
                    "beta at the start {} deg",
                    b.to_degrees()
                );
                // The term's own contribution moves beta toward 90 deg.
                let toward = (std::f64::consts::FRAC_PI_2 - b).signum();
                assert!(
                    (with_term - without) * toward > 1e-4,
                    "{backend} {rule} from beta0 = {beta0}: d beta/dt {with_term:.3e} with the term, {without:.3e} without"
                );
            }
        }
    }
}

#[test]
fn in_closed_loop_ivf_holds_beta_near_90_on_the_approach_and_vf_does_not() {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load("exp2", &robot).unwrap();
    e.subjects = 2;
    e.trials = 1;
    e.schemes = vec![Scheme::Ivf, Scheme::Vf];
    let rows = run_experiment(
        &e,
        &robot,
        Backend::QP_GOLDFARB_IDNANI,
        Record::Metrics,
        &|| {},
    )
    .unwrap();
    let approach = |s: Scheme| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.metrics.scheme == s)
            .map(|r| r.metrics.beta_approach_mean_deg)
            .collect()
    };
    let (ivf, vf) = (approach(Scheme::Ivf), approach(Scheme::Vf));
    for (i, v) in ivf.iter().zip(&vf) {
        assert!(*i > 85.0, "I-VF's approach beta {i} deg");
        assert!(i - v > 15.0, "I-VF {i} deg against VF {v} deg");
    }
}

fn snapshot_rows(name: &str) -> Vec<TrialRow> {
    let robot = kuka_lbr_med7_r800();
    let mut e = Experiment::load(name, &robot).unwrap();
    e.subjects = 3;
    e.trials = 1;
    run_experiment(
        &e,
        &robot,
        Backend::QP_GOLDFARB_IDNANI,
        Record::Metrics,
        &|| {},
    )
    .unwrap()
    .into_iter()
    .map(|r| r.metrics)
    .collect()
}

fn to_csv(rows: &[TrialRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// Whether two CSV fields agree: numbers within [`SNAPSHOT_RTOL`], everything else exactly.
fn agree(a: &str, b: &str) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) if x.is_nan() && y.is_nan() => true,
        (Ok(x), Ok(y)) => (x - y).abs() <= SNAPSHOT_RTOL * x.abs().max(y.abs()).max(1e-9),
        _ => a == b,
    }
}

#[test]
fn the_paper_experiments_reproduce_their_snapshot() {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/snapshots"));
    for name in ["exp1", "exp2"] {
        let now = to_csv(&snapshot_rows(name));
        let path = dir.join(format!("{name}_3x1.csv"));
        if std::env::var_os("IVF_UPDATE_SNAPSHOTS").is_some() {
            std::fs::write(&path, &now).unwrap();
            continue;
        }
        let then = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; write it with IVF_UPDATE_SNAPSHOTS=1 cargo test -p ivf-sim --test golden",
                path.display()
            )
        });
        let (a, b): (Vec<&str>, Vec<&str>) = (then.lines().collect(), now.lines().collect());
        assert_eq!(a.len(), b.len(), "{name}: rows");
        assert_eq!(a[0], b[0], "{name}: columns");
        let header: Vec<&str> = a[0].split(',').collect();
        for (k, (x, y)) in a.iter().zip(&b).enumerate().skip(1) {
            for (c, (u, v)) in x.split(',').zip(y.split(',')).enumerate() {
                assert!(
                    agree(u, v),
                    "{name} row {k}, {}: snapshot {u}, now {v}",
                    header[c]
                );
            }
        }
    }
}
