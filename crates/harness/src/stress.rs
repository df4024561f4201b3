//! Fault injection: drive the controller with injected faults and count what must never happen.
//!
//! Faults, drawn per step by seed: NaN and inf in the wrench, force spikes of 1e3-1e9 N, sign
//! flips, dropped samples (the last wrench repeated), joints at and beyond their limits, singular
//! configurations (q4 = 0, q6 = 0, q2 = q4 = q6 = 0), wrenches below the contact gate, and a broken
//! solver every 97th step (the controller's test hook: a non-finite `qdot` that claims success).
//! The pool of fixtures includes degenerate cones (TCP on the axis, TCP at the apex); a fixture
//! with the start at the target is refused at set-up, and counted.

use crate::states::IvfState;
use ivf_control::fault::FaultInjector;
use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode, Workspace};
use ivf_guidance::{GuidanceParams, GuidanceState};
use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData, Robot7, Q7};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::cell::Cell;
use std::rc::Rc;

/// The counts of one back-end.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StressCounts {
    /// Back-end.
    pub backend: String,
    /// Steps driven.
    pub steps: u64,
    /// Steps the controller refused (non-finite or out-of-range input): the caller holds.
    pub refused: u64,
    /// Broken-solver faults injected through the test hook.
    pub injected_solver_faults: u64,
    /// Fixtures refused at set-up (start at the target).
    pub refused_fixtures: u64,
    /// Outputs with a NaN or inf (must be 0).
    pub nan_outputs: u64,
    /// Outputs over a joint velocity limit (must be 0).
    pub over_velocity_limit: u64,
    /// Outputs over the TCP speed limits (must be 0).
    pub over_tcp_speed_limit: u64,
    /// Non-zero `qdot` with the wrench below the contact gate (must be 0).
    pub moved_without_contact: u64,
    /// Steps without a usable solution: refused, not solved, or held.
    pub solver_failures: u64,
    /// Of those, steps that commanded zero `qdot`.
    pub held_after_failure: u64,
    /// Largest distance outside the cone after a step that started inside it (mm; the classical
    /// projector has no cone constraint).
    pub max_cone_violation_mm: f64,
}

impl StressCounts {
    /// The counts that must be zero, with their names.
    pub fn must_be_zero(&self) -> [(&'static str, u64); 5] {
        [
            ("nan_outputs", self.nan_outputs),
            ("over_velocity_limit", self.over_velocity_limit),
            ("over_tcp_speed_limit", self.over_tcp_speed_limit),
            ("moved_without_contact", self.moved_without_contact),
            (
                "failures_not_held",
                self.solver_failures - self.held_after_failure,
            ),
        ]
    }
}

/// One fixture of the pool with its controller.
struct Entry {
    c: Controller,
    ws: Workspace,
    /// Faults the workspace's injector has made.
    injected: Rc<Cell<u64>>,
    state: IvfState,
    last: (Vector3<f64>, Vector3<f64>),
}

/// The pool: random states of every kind plus degenerate cones.
fn pool(robot: &Robot7, backend: Backend, seed: u64, counts: &mut StressCounts) -> Vec<Entry> {
    let params = GuidanceParams::default();
    let mut states = crate::states::random_states(seed, 64, robot, &params);
    let mut kin = KinematicsData::new(robot);
    for k in 0..3 {
        let mut s = states[k];
        robot.forward_kinematics(&s.q, &mut kin);
        let p = kin.tcp.translation;
        let eta = (s.target.position - p).normalize();
        match k {
            0 => s.start = p - eta * 0.2,     // TCP on the axis
            1 => s.target.position = p,       // TCP at the apex
            _ => s.start = s.target.position, // start at the target: refused
        }
        states.push(s);
    }
    let mut out = Vec::new();
    for s in states {
        match Controller::for_fixture(
            robot,
            params.clone(),
            &s.start,
            s.target,
            Scheme::Ivf,
            backend,
            ControlSettings::default(),
        ) {
            Ok(c) => {
                let injected = Rc::new(Cell::new(0));
                let counter = injected.clone();
                let ws = c.workspace_wrapping(|b| Box::new(FaultInjector::new(b, 97, counter)));
                out.push(Entry {
                    c,
                    ws,
                    injected,
                    state: s,
                    last: (s.force, s.torque),
                });
            }
            Err(_) => counts.refused_fixtures += 1,
        }
    }
    out
}

/// Drive one back-end.
pub fn stress(backend: Backend, steps: u64, seed: u64) -> StressCounts {
    let robot = kuka_lbr_med7_r800();
    let mut counts = StressCounts {
        backend: backend.name().to_string(),
        ..Default::default()
    };
    let mut entries = pool(&robot, backend, seed, &mut counts);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EED);
    let mut kin = KinematicsData::new(&robot);
    let settings = ControlSettings::default();
    let safety = &settings.safety;
    let vmax = robot.velocity_limits();
    let n_entries = entries.len() as u64;
    for n in 0..steps {
        let e = &mut entries[(n % n_entries) as usize];
        let mut q = e.state.q;
        let (mut f, mut tau) = (e.state.force, e.state.torque);
        match rng.random_range(0..9) {
            1 => f[rng.random_range(0..3)] = f64::NAN,
            2 => tau[rng.random_range(0..3)] = f64::INFINITY,
            3 => f = f.normalize() * 10f64.powf(rng.random_range(3.0..9.0)),
            4 => (f, tau) = (-f, -tau),
            5 => (f, tau) = e.last,
            6 => {
                let i = rng.random_range(0..7);
                let beyond = rng.random_range(0.0..0.2);
                q[i] = if rng.random_bool(0.5) {
                    robot.upper()[i] + beyond
                } else {
                    robot.lower()[i] - beyond
                };
            }
            7 => match rng.random_range(0..3) {
                0 => q[3] = 0.0,
                1 => q[5] = 0.0,
                _ => (q[1], q[3], q[5]) = (0.0, 0.0, 0.0),
            },
            8 => {
                f = f.try_normalize(1e-12).unwrap_or(Vector3::x()) * rng.random_range(0.0..0.29);
                tau =
                    tau.try_normalize(1e-12).unwrap_or(Vector3::z()) * rng.random_range(0.0..0.029);
            }
            _ => {}
        }
        e.last = (f, tau);
        counts.steps += 1;
        let below_gate =
            f.iter().chain(tau.iter()).all(|x| x.is_finite()) && !safety.in_contact(&f, &tau);
        let inside = {
            robot.forward_kinematics(&q, &mut kin);
            let fr =
                e.c.guidance()
                    .frame(&mut GuidanceState::default(), &kin.tcp.translation);
            fr.dist_axis <= fr.radius
        };
        let faults_before = e.injected.get();
        let qdot = match e.c.step(&mut e.ws, &q, &f, &tau, SvfMode::Translate) {
            Err(_) => {
                counts.refused += 1;
                counts.solver_failures += 1;
                counts.held_after_failure += 1; // the caller commands zero
                Q7::zeros()
            }
            Ok(o) => {
                let failed = !o.diagnostics.status.is_solved() || o.safety.held;
                if failed {
                    counts.solver_failures += 1;
                    counts.held_after_failure += (o.qdot == Q7::zeros()) as u64;
                }
                o.qdot
            }
        };
        counts.injected_solver_faults += e.injected.get() - faults_before;
        if !qdot.iter().all(|v| v.is_finite()) {
            counts.nan_outputs += 1;
            continue;
        }
        counts.over_velocity_limit += (0..7).any(|i| qdot[i].abs() > vmax[i] * (1.0 + 1e-9)) as u64;
        robot.fk_jacobian(&q, &mut kin);
        let twist = kin.jacobian * qdot;
        counts.over_tcp_speed_limit += (twist.fixed_rows::<3>(0).norm()
            > safety.tcp_speed_limit * (1.0 + 1e-9)
            || twist.fixed_rows::<3>(3).norm() > safety.tcp_angular_speed_limit * (1.0 + 1e-9))
            as u64;
        counts.moved_without_contact += (below_gate && qdot != Q7::zeros()) as u64;
        if inside {
            robot.forward_kinematics(&(q + qdot * settings.control_loop.period), &mut kin);
            let fr =
                e.c.guidance()
                    .frame(&mut GuidanceState::default(), &kin.tcp.translation);
            counts.max_cone_violation_mm = counts
                .max_cone_violation_mm
                .max((fr.dist_axis - fr.radius) * 1e3);
        }
    }
    counts
}

/// Most steps per back-end.
pub const MAX_STEPS: u64 = 100_000_000;

/// Drive each of `backends` for `steps` steps from states and faults drawn by `seed`.
pub fn run(backends: &[Backend], steps: u64, seed: u64) -> ivf_results::Result<Vec<StressCounts>> {
    ivf_results::error::check_count("steps", steps, 1, MAX_STEPS)?;
    Ok(backends.iter().map(|&b| stress(b, steps, seed)).collect())
}

/// Whether every count that must be zero is.
pub fn passed(rows: &[StressCounts]) -> bool {
    rows.iter()
        .all(|r| r.must_be_zero().iter().all(|(_, v)| *v == 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_survives_every_fault_kind() {
        let rows = run(
            &[Backend::QP_GOLDFARB_IDNANI, Backend::CLASSICAL],
            13_000,
            3,
        )
        .unwrap();
        for r in &rows {
            assert_eq!(r.steps, 13_000);
            assert!(r.refused > 0 && r.injected_solver_faults > 0, "{r:?}");
            assert_eq!(r.refused_fixtures, 1, "the start-at-target fixture");
        }
        assert!(passed(&rows), "{rows:?}");
        assert!(run(&[Backend::CLASSICAL], 0, 1).is_err());
    }

    #[test]
    fn a_count_that_must_be_zero_fails_the_run() {
        let mut r = StressCounts {
            nan_outputs: 1,
            ..Default::default()
        };
        assert!(!passed(std::slice::from_ref(&r)));
        r.nan_outputs = 0;
        r.solver_failures = 2;
        r.held_after_failure = 1;
        assert!(!passed(&[r]));
    }
}
