//! One closed-loop trial: the [`plant`] at period `T`, the controller of a scheme
//! with its IK back-end, and an operator; the [`metrics`](crate::metrics) accumulated per step
//! and the [`recording`](crate::recording) kept beside them. Everything is allocated at set-up;
//! the step loop does not allocate.

use crate::metrics::{
    BetaTrack, ConeViolation, RotationToDo, StepCounts, StepTimes, TaskPhase, Work,
};
use crate::operator::{Felt, Operator, Phase, Subject};
use crate::plant;
use crate::recording::Recorder;
use ivf_control::{Backend, ControlError, ControlSettings, Controller, Scheme, SvfMode};
use ivf_guidance::{beta, GuidanceParams, Target};
use ivf_kinematics::{so3, KinematicsData, Robot7, Q7};
use rand::Rng;

pub use crate::metrics::{approach_beta, beta_profile, ApproachBeta};
pub use crate::recording::Record;
use ivf_results::row::{TrajectoryRow, TrialRow, APPROACH_EXCLUDE_M, PROFILE_BINS};

/// Everything a trial needs besides the subject.
#[derive(Clone, Debug)]
pub struct TrialSetup {
    /// Scheme.
    pub scheme: Scheme,
    /// IK back-end.
    pub backend: Backend,
    /// Control settings.
    pub control: ControlSettings,
    /// Guidance parameters.
    pub guidance: GuidanceParams,
    /// Start configuration.
    pub q0: Q7,
    /// Target pose.
    pub target: Target,
    /// Time-out (s).
    pub timeout_s: f64,
    /// Success thresholds: position (m), orientation (rad).
    pub success: (f64, f64),
    /// What is recorded.
    pub record: Record,
    /// The contact phase's length (s) when it is its partner's (`ivf-nobeta-wait`), else the
    /// subject ends it.
    pub contact_duration: Option<f64>,
}

/// A finished trial.
#[derive(Clone, Debug)]
pub struct TrialResult {
    /// Its row of `trials.csv`.
    pub metrics: TrialRow,
    /// Per-step state, when recorded.
    pub trajectory: Vec<TrajectoryRow>,
    /// beta (deg) along normalised progress `1 - dist/dist0`: the mean of the steps whose
    /// progress falls in bin `k` of [`PROFILE_BINS`] equal bins of [0, 1] (NaN where none did,
    /// or beta was undefined in all of them). Steps within [`APPROACH_EXCLUDE_M`] of the target
    /// are left out, as in the approach metric: there `eta_g` points anywhere. The paper's
    /// Fig. 9 curve, per trial.
    pub beta_profile: [f64; PROFILE_BINS],
    /// The TCP position (m, base frame) every [`PATH_SAMPLE_S`](ivf_results::row::PATH_SAMPLE_S),
    /// for path figures.
    pub tcp_path: Vec<[f64; 3]>,
}

/// Run a trial. `rng` drives the operator's noise.
pub fn run_trial<R: Rng>(
    robot: &Robot7,
    setup: &TrialSetup,
    subject: Subject,
    ids: (usize, usize),
    rng: &mut R,
) -> Result<TrialResult, ControlError> {
    let dt = setup.control.control_loop.period;
    let start = ivf_control::start_pose(robot, &setup.q0);
    let controller = Controller::for_fixture(
        robot,
        setup.guidance.clone(),
        &start.translation,
        setup.target,
        setup.scheme,
        setup.backend,
        setup.control.clone(),
    )?;
    let mut ws = controller.workspace();
    // For the final pose (allocated here: the loop does not allocate).
    let mut kin = KinematicsData::new(robot);
    let mut op = Operator::new(subject, setup.scheme, dt, rng)
        .with_tolerance(setup.success.0, setup.success.1);
    if let Some(d) = setup.contact_duration {
        op = op.with_contact_duration(d);
    }
    let max_steps = (setup.timeout_s / dt).ceil() as usize;
    let target = &setup.target;
    let beta_initial = beta::beta(&start, target).map_or(f64::NAN, |b| b.beta.to_degrees());
    let dist0 = (target.position - start.translation).norm();
    let mut betas = BetaTrack::new(beta_initial, dist0, max_steps + 1);
    let (mut work, mut counts, mut times) =
        (Work::default(), StepCounts::default(), StepTimes::default());
    let (mut cone, mut to_do) = (ConeViolation::default(), RotationToDo::new(dist0));
    let mut recorder = Recorder::new(setup.record, max_steps, dt);
    // The TCP's own speed (mm/s) at each contact-phase step, for its median at the end.
    let mut own_speeds: Vec<f64> = Vec::with_capacity(max_steps);
    let mut q = setup.q0;
    let mut felt = Felt::default();
    let mut steps = 0usize;
    let mut timed_out = true;
    while steps < max_steps {
        let t = steps as f64 * dt;
        // The operator feels the pose at q; the step below reuses this FK, so the step's compute
        // time is this call's plus the step's own (the controller times itself: reading the
        // clock again around it cost 8 % of a trial).
        let t0 = controller.clock().now();
        let tcp = controller.kinematics(&mut ws, &q).tcp;
        let fk_ns = controller.clock().nanos_since(t0);
        let (f, tau) = op.step(t, dt, &tcp, &felt, target, rng);
        if op.phase == Phase::Done {
            timed_out = false;
            break;
        }
        let Ok(step) = controller.step(&mut ws, &q, &f, &tau, op.svf_mode()) else {
            // The operator model gives finite wrenches: a refusal is a failure, no motion, and
            // no time recorded (nothing was computed).
            counts.push_refused();
            steps += 1;
            continue;
        };
        times.push(fk_ns + (step.safety.compute_us * 1e3).round() as u64);
        counts.push_step(&step);
        work.push_wrench(&f, &tau, dt);
        to_do.push(&ws.kin.tcp, target);
        let motion = plant::integrate(robot, &ws.kin, &q, &step.qdot, dt);
        counts.push_clipping(motion.clipped);
        felt = Felt {
            tcp_velocity: motion.v,
            own_velocity: motion.v - step.guidance.v,
        };
        let dist = (target.position - ws.kin.tcp.translation).norm();
        let phase = if op.phase == Phase::Settle {
            TaskPhase::Contact
        } else if dist < APPROACH_EXCLUDE_M
            || (setup.scheme == Scheme::Svf && op.svf_mode() == SvfMode::Rotate)
        {
            TaskPhase::InPlace
        } else {
            TaskPhase::Approach
        };
        work.push_motion((&f, &tau), (&motion.v, &motion.w), dt, phase);
        if phase == TaskPhase::Contact {
            own_speeds.push(felt.own_velocity.norm() * 1e3);
        }
        let b = step
            .diagnostics
            .beta_before
            .map_or(f64::NAN, f64::to_degrees);
        betas.push(work.path_m, dist, b);
        let out = &step.guidance;
        if setup.scheme.has_cone() {
            cone.push(&out.frame);
        }
        recorder.push(steps, &ws.kin.tcp, || {
            TrajectoryRow::new(t, &q, &ws.kin.tcp, (&f, &tau), out, b)
        });
        q = motion.q;
        steps += 1;
    }
    robot.forward_kinematics(&q, &mut kin);
    let pos_err = (target.position - kin.tcp.translation).norm();
    let ori_err = so3::angle_between(&kin.tcp.rotation, &target.rotation);
    let beta = betas.summary(work.path_m);
    let metrics = TrialRow {
        scheme: setup.scheme,
        backend: setup.backend,
        subject: ids.0,
        trial: ids.1,
        seed: 0,
        success: !timed_out && pos_err <= setup.success.0 && ori_err <= setup.success.1,
        timed_out,
        time_s: steps as f64 * dt,
        position_error_mm: pos_err * 1e3,
        orientation_error_deg: ori_err.to_degrees(),
        path_length_m: work.path_m,
        energy_j: work.energy_j,
        energy_approach_j: work.energy_by_phase_j[TaskPhase::Approach as usize],
        energy_contact_j: work.energy_by_phase_j[TaskPhase::Contact as usize],
        energy_in_place_j: work.energy_by_phase_j[TaskPhase::InPlace as usize],
        effort_force_ns: work.effort_force_ns,
        effort_torque_nms: work.effort_torque_nms,
        rotation_to_do_at_50_deg: to_do.at_deg[0],
        rotation_to_do_at_90_deg: to_do.at_deg[1],
        infeasible_steps: counts.infeasible,
        contact_phase_s: op.settle_s,
        contact_timed_out: op.settle_timed_out,
        time_after_contact_s: steps as f64 * dt - op.settle_s,
        energy_after_contact_j: work.energy_j - work.energy_by_phase_j[TaskPhase::Contact as usize],
        work_per_metre_j_per_m: {
            let path = work.path_by_phase_m[TaskPhase::Approach as usize];
            if path > 0.0 {
                work.energy_by_phase_j[TaskPhase::Approach as usize] / path
            } else {
                f64::NAN
            }
        },
        // Sorted in the trial's own buffer: a longer trial allocates no more at its end.
        beta_term_speed_mm_s: {
            own_speeds.sort_unstable_by(f64::total_cmp);
            ivf_results::stats::quantile_sorted(&own_speeds, 0.5)
        },
        mode_switches: op.mode_switches,
        beta_last10_mean_deg: beta.last10.0,
        beta_last10_sd_deg: beta.last10.1,
        beta_approach_mean_deg: beta.approach.mean_deg,
        beta_approach_abs_dev_deg: beta.approach.abs_dev_deg,
        beta_approach_samples_excluded: beta.approach.excluded,
        beta_initial_deg: beta.initial_deg,
        max_cone_violation_mm: if setup.scheme.has_cone() {
            cone.max_mm()
        } else {
            f64::NAN
        },
        joint_clipping_steps: counts.joint_clipping,
        solver_failures: counts.solver_failures,
        tcp_limited_steps: counts.tcp_limited,
        timing: times.summary(steps),
    };
    let (trajectory, tcp_path) = recorder.finish(&kin.tcp.translation);
    Ok(TrialResult {
        metrics,
        trajectory,
        beta_profile: beta.profile,
        tcp_path,
    })
}
