//! One closed-loop trial: a kinematic robot at period `T` (`q += qdot T`, joint limits enforced
//! and clipping counted), the guidance layer of a scheme, an IK back-end and an operator.
//! Everything is allocated at set-up; the step loop does not allocate.

use crate::operator::{Operator, Phase, Subject};
use ivf_control::{Backend, ControlError, ControlSettings, Controller, Scheme};
use ivf_guidance::{beta, GuidanceParams, Target};
use ivf_kinematics::{so3, KinematicsData, Robot7, Q7};
use nalgebra::{Vector3, Vector6};
use rand::Rng;
use serde::Serialize;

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
}

/// What a trial records beside its metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Record {
    /// The metrics only.
    Metrics,
    /// The metrics and the per-step trajectory.
    Trajectory,
}

/// Per-trial metrics (one CSV row; columns documented in `docs/experiments.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialMetrics {
    /// Scheme.
    pub scheme: Scheme,
    /// Back-end.
    pub backend: Backend,
    /// Subject index.
    pub subject: usize,
    /// Trial index.
    pub trial: usize,
    /// Seed of the trial's noise (the same for every scheme: paired trials).
    pub seed: u64,
    /// Final errors within the thresholds, and no time-out.
    pub success: bool,
    /// The operator never judged the target reached.
    pub timed_out: bool,
    /// Time to the operator's stop (s).
    pub time_s: f64,
    /// Final position error (mm).
    pub position_error_mm: f64,
    /// Final orientation error (deg).
    pub orientation_error_deg: f64,
    /// TCP path length (m).
    pub path_length_m: f64,
    /// Work done by the operator's wrench on the robot (J).
    pub energy_j: f64,
    /// Effort: the integral of the operator's force magnitude over time (N s). (ours)
    pub effort_force_ns: f64,
    /// Effort: the integral of the operator's torque magnitude over time (N m s). (ours)
    pub effort_torque_nms: f64,
    /// True orientation error when the TCP first came within [`APPROACH_EXCLUDE_M`] of the target
    /// (deg; NaN if it never did): the rotation still to do on arrival, which the final error
    /// (set by the operator's stopping threshold) hides.
    pub orientation_error_on_arrival_deg: f64,
    /// Control steps whose QP was infeasible (the arm was held).
    pub infeasible_steps: u64,
    /// I-VF: how long the operator's contact phase lasted (s; 0 without one).
    pub settle_s: f64,
    /// I-VF: the contact phase ended at its limit, not by its criterion (the robot never stopped).
    pub settle_timed_out: bool,
    /// S-VF: mode switches made.
    pub mode_switches: u32,
    /// Mean beta over the steps of the last 10 % of the path (deg), equal weight per step: the
    /// paper's wording read literally. The steps crowd where the TCP is slow, near the target,
    /// where beta means nothing, so the summary shows the approach means instead; the column
    /// stays for comparison with that reading.
    pub beta_last10_mean_deg: f64,
    /// Standard deviation of beta over the steps of the last 10 % of the path (deg).
    pub beta_last10_sd_deg: f64,
    /// beta over the approach (deg): samples with normalised progress `1 - dist/dist0` in
    /// [0.9, 1), farther than [`APPROACH_EXCLUDE_M`] from the target, each weighted by the
    /// progress made in its step (dwelling adds nothing).
    pub beta_approach_mean_deg: f64,
    /// `|90 deg - beta|` over the same samples and weights (deg): 60 and 120 deg are equally poor.
    pub beta_approach_abs_dev_deg: f64,
    /// Samples in the progress window left out: within [`APPROACH_EXCLUDE_M`] of the target, or
    /// beta undefined.
    pub beta_approach_samples_excluded: u64,
    /// beta at the start (deg).
    pub beta_initial_deg: f64,
    /// Largest distance outside the cone (mm; 0 when never outside; NaN for Adm).
    pub max_cone_violation_mm: f64,
    /// Control steps in which a joint limit clipped the update.
    pub joint_clipping_steps: u64,
    /// Control steps whose solver did not return a solution, whose step was refused, or whose
    /// output the controller held (the robot did not move).
    pub solver_failures: u64,
    /// Control steps scaled down by the hand-guiding TCP speed limits.
    pub tcp_limited_steps: u64,
    /// Compute time (wall clock, so not reproducible: kept out of the CSV of metrics).
    #[serde(skip)]
    pub timing: StepTiming,
}

/// The final zone left out of the approach metric (m): within it `eta_g` points anywhere. (ours)
pub const APPROACH_EXCLUDE_M: f64 = 0.005;

/// Compute time of the control steps of a trial, in microseconds: the FK and Jacobian at the
/// step's `q` (timed by the trial) plus [`Controller::step`]'s own `compute_us`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTiming {
    /// Mean.
    pub step_time_mean_us: f64,
    /// Median.
    pub step_time_p50_us: f64,
    /// 99th percentile.
    pub step_time_p99_us: f64,
    /// Largest.
    pub step_time_max_us: f64,
    /// Control steps.
    pub steps: usize,
}

/// One recorded step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrajectoryRow {
    /// Time (s).
    pub t: f64,
    /// Joint positions.
    pub q: [f64; 7],
    /// TCP position (m).
    pub p: [f64; 3],
    /// TCP orientation as a rotation vector (rad).
    pub r: [f64; 3],
    /// Force (N).
    pub f: [f64; 3],
    /// Torque (N m).
    pub tau: [f64; 3],
    /// Commanded linear velocity (m/s).
    pub v: [f64; 3],
    /// Commanded angular velocity (rad/s).
    pub omega: [f64; 3],
    /// beta (deg; NaN where undefined).
    pub beta_deg: f64,
    /// Cone radius at the TCP (m).
    pub cone_radius: f64,
    /// Distance to the cone axis (m).
    pub dist_axis: f64,
}

/// A finished trial.
#[derive(Clone, Debug)]
pub struct TrialResult {
    /// Metrics.
    pub metrics: TrialMetrics,
    /// Per-step state, when recorded.
    pub trajectory: Vec<TrajectoryRow>,
    /// beta (deg) along normalised progress `1 - dist/dist0`: the mean of the steps whose
    /// progress falls in bin `k` of [`PROFILE_BINS`] equal bins of [0, 1] (NaN where none did,
    /// or beta was undefined in all of them). Steps within [`APPROACH_EXCLUDE_M`] of the target
    /// are left out, as in the approach metric: there `eta_g` points anywhere. The paper's
    /// Fig. 9 curve, per trial.
    pub beta_profile: [f64; PROFILE_BINS],
    /// The TCP position (m, base frame) every [`PATH_SAMPLE_S`], for path figures.
    pub tcp_path: Vec<[f64; 3]>,
}

/// Bins of normalised progress in [`TrialResult::beta_profile`].
pub const PROFILE_BINS: usize = 20;
/// Sampling period of [`TrialResult::tcp_path`] (s).
pub const PATH_SAMPLE_S: f64 = 0.02;

/// Mean beta per progress bin from per-step `(path, distance to target, beta in deg)` records.
pub fn beta_profile(records: &[(f64, f64, f64)], dist0: f64) -> [f64; PROFILE_BINS] {
    let (mut sum, mut n) = ([0.0; PROFILE_BINS], [0u32; PROFILE_BINS]);
    for &(_, dist, beta) in records {
        let progress = 1.0 - dist / dist0;
        if beta.is_finite() && (0.0..=1.0).contains(&progress) && dist >= APPROACH_EXCLUDE_M {
            let k = ((progress * PROFILE_BINS as f64) as usize).min(PROFILE_BINS - 1);
            sum[k] += beta;
            n[k] += 1;
        }
    }
    std::array::from_fn(|k| {
        if n[k] > 0 {
            sum[k] / n[k] as f64
        } else {
            f64::NAN
        }
    })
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
    let mut op = Operator::new(subject, setup.scheme, dt, rng);
    let max_steps = (setup.timeout_s / dt).ceil() as usize;
    // Preallocated records: (path length so far, distance to the target, beta) per step, and
    // the trajectory.
    let mut betas: Vec<(f64, f64, f64)> = Vec::with_capacity(max_steps + 1);
    let dist0 = (setup.target.position - start.translation).norm();
    let mut trajectory = Vec::with_capacity(if setup.record == Record::Trajectory {
        max_steps + 1
    } else {
        0
    });
    let path_every = ((PATH_SAMPLE_S / dt).round() as usize).max(1);
    let mut tcp_path = Vec::with_capacity(max_steps / path_every + 2);
    let mut q = setup.q0;
    let beta_initial = beta::beta(&start, &setup.target).map_or(f64::NAN, |b| b.beta.to_degrees());
    let (mut path, mut energy, mut cone_viol) = (0.0, 0.0, 0.0f64);
    let (mut clipping, mut failures, mut tcp_limited) = (0u64, 0u64, 0u64);
    // Step times (ns) into a histogram allocated here, so the loop does not allocate.
    let mut times = crate::stats::new_histogram();
    let mut velocity = Vector3::zeros();
    let (mut effort_f, mut effort_tau, mut infeasible) = (0.0, 0.0, 0u64);
    let mut arrival_error = f64::NAN;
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
        let (f, tau) = op.step(
            t,
            dt,
            &tcp,
            &velocity,
            &setup.target.position,
            &setup.target.rotation,
            rng,
        );
        if op.phase == Phase::Done {
            timed_out = false;
            break;
        }
        let step = controller.step(&mut ws, &q, &f, &tau, op.svf_mode());
        let Ok(step) = step else {
            // The operator model gives finite wrenches: a refusal is a failure, no motion, and
            // no time recorded (nothing was computed).
            failures += 1;
            steps += 1;
            continue;
        };
        let step_ns = (step.safety.compute_us * 1e3).round() as u64;
        times.saturating_record((fk_ns + step_ns).max(1));
        if !step.diagnostics.status.is_solved() || step.safety.held {
            failures += 1;
        }
        infeasible += (step.diagnostics.status == ivf_qp::QpStatus::PrimalInfeasible) as u64;
        effort_f += f.norm() * dt;
        effort_tau += tau.norm() * dt;
        if arrival_error.is_nan()
            && (setup.target.position - ws.kin.tcp.translation).norm() < APPROACH_EXCLUDE_M
        {
            arrival_error =
                so3::angle_between(&ws.kin.tcp.rotation, &setup.target.rotation).to_degrees();
        }
        tcp_limited += (step.safety.tcp_speed_scale < 1.0) as u64;
        // Kinematic robot: integrate, enforce the joint limits.
        let mut qn = q + step.qdot * dt;
        let mut clipped = false;
        for i in 0..7 {
            let c = qn[i].clamp(robot.lower()[i], robot.upper()[i]);
            clipped |= c != qn[i];
            qn[i] = c;
        }
        clipping += clipped as u64;
        // The TCP's spatial velocity over the period actually moved.
        let tcp_velocity: Vector6<f64> = ws.kin.jacobian * ((qn - q) / dt);
        let v: Vector3<f64> = tcp_velocity.fixed_rows::<3>(0).into_owned();
        let w: Vector3<f64> = tcp_velocity.fixed_rows::<3>(3).into_owned();
        velocity = v;
        path += v.norm() * dt;
        energy += (f.dot(&v) + tau.dot(&w)) * dt;
        let b = step
            .diagnostics
            .beta_before
            .map_or(f64::NAN, f64::to_degrees);
        betas.push((
            path,
            (setup.target.position - ws.kin.tcp.translation).norm(),
            b,
        ));
        let out = &step.guidance;
        if setup.scheme.has_cone() {
            cone_viol = cone_viol.max(out.frame.dist_axis - out.frame.radius);
        }
        if steps.is_multiple_of(path_every) {
            tcp_path.push(ws.kin.tcp.translation.into());
        }
        if setup.record == Record::Trajectory {
            trajectory.push(TrajectoryRow {
                t,
                q: q.into(),
                p: ws.kin.tcp.translation.into(),
                r: so3::log(&ws.kin.tcp.rotation).into(),
                f: f.into(),
                tau: tau.into(),
                v: out.v.into(),
                omega: out.omega.into(),
                beta_deg: b,
                cone_radius: out.frame.radius,
                dist_axis: out.frame.dist_axis,
            });
        }
        q = qn;
        steps += 1;
    }
    robot.forward_kinematics(&q, &mut kin);
    let pos_err = (setup.target.position - kin.tcp.translation).norm();
    let ori_err = so3::angle_between(&kin.tcp.rotation, &setup.target.rotation);
    // Two passes over the record instead of collecting: no allocation after set-up.
    let last = || {
        betas
            .iter()
            .filter(|(s, _, b)| *s >= 0.9 * path && b.is_finite())
            .map(|(_, _, b)| *b)
    };
    let (mean, sd) = crate::stats::mean_sd(last);
    let approach = approach_beta(&betas, dist0);
    let metrics = TrialMetrics {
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
        path_length_m: path,
        energy_j: energy,
        effort_force_ns: effort_f,
        effort_torque_nms: effort_tau,
        orientation_error_on_arrival_deg: arrival_error,
        infeasible_steps: infeasible,
        settle_s: op.settle_s,
        settle_timed_out: op.settle_timed_out,
        mode_switches: op.mode_switches,
        beta_last10_mean_deg: mean,
        beta_last10_sd_deg: sd,
        beta_approach_mean_deg: approach.mean_deg,
        beta_approach_abs_dev_deg: approach.abs_dev_deg,
        beta_approach_samples_excluded: approach.excluded,
        beta_initial_deg: beta_initial,
        max_cone_violation_mm: if setup.scheme.has_cone() {
            cone_viol.max(0.0) * 1e3
        } else {
            f64::NAN
        },
        joint_clipping_steps: clipping,
        solver_failures: failures,
        tcp_limited_steps: tcp_limited,
        timing: StepTiming {
            step_time_mean_us: times.mean() * 1e-3,
            step_time_p50_us: times.value_at_quantile(0.5) as f64 * 1e-3,
            step_time_p99_us: times.value_at_quantile(0.99) as f64 * 1e-3,
            step_time_max_us: times.max() as f64 * 1e-3,
            steps,
        },
    };
    let beta_profile = beta_profile(&betas, dist0);
    tcp_path.push(kin.tcp.translation.into());
    Ok(TrialResult {
        metrics,
        trajectory,
        beta_profile,
        tcp_path,
    })
}

#[cfg(test)]
mod profile_tests {
    use super::*;

    #[test]
    fn beta_profile_bins_by_progress_and_skips_undefined() {
        // dist0 = 1: progress 0.01 -> bin 0, 0.5 -> bin 10, 0.97 and 0.99 -> bin 19.
        let r = [
            (0.0, 0.99, 10.0),
            (0.0, 0.99, 20.0),
            (0.0, 0.5, 70.0),
            (0.0, 0.5, f64::NAN),
            (0.0, 0.03, 80.0),
            (0.0, 0.01, 84.0),
            (0.0, 0.004, 90.0), // within 5 mm of the target: left out
            (0.0, 1.2, 5.0),    // moved away: progress < 0, left out
        ];
        let p = beta_profile(&r, 1.0);
        assert_eq!(p[0], 15.0);
        assert_eq!(p[10], 70.0);
        assert_eq!(p[19], 82.0);
        assert!(p[1].is_nan() && p[18].is_nan());
    }
}

/// beta over the approach (see [`TrialMetrics::beta_approach_mean_deg`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachBeta {
    /// Progress-weighted mean (deg; NaN without samples).
    pub mean_deg: f64,
    /// Progress-weighted mean of `|90 - beta|` (deg).
    pub abs_dev_deg: f64,
    /// Window samples left out.
    pub excluded: u64,
}

/// The approach metric from per-step `(path, distance to target, beta in deg)` records.
pub fn approach_beta(records: &[(f64, f64, f64)], dist0: f64) -> ApproachBeta {
    let (mut w_sum, mut b_sum, mut d_sum, mut excluded) = (0.0, 0.0, 0.0, 0u64);
    let mut prev = 0.0f64;
    for &(_, dist, beta) in records {
        let progress = 1.0 - dist / dist0;
        let gained = (progress - prev).max(0.0);
        prev = progress;
        if !(0.9..1.0).contains(&progress) {
            continue;
        }
        if dist < APPROACH_EXCLUDE_M || !beta.is_finite() {
            excluded += 1;
            continue;
        }
        w_sum += gained;
        b_sum += gained * beta;
        d_sum += gained * (90.0 - beta).abs();
    }
    if w_sum > 0.0 {
        ApproachBeta {
            mean_deg: b_sum / w_sum,
            abs_dev_deg: d_sum / w_sum,
            excluded,
        }
    } else {
        ApproachBeta {
            mean_deg: f64::NAN,
            abs_dev_deg: f64::NAN,
            excluded,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_approach_window_weights_by_progress_and_excludes_the_final_zone() {
        // dist0 = 1 m: progress 0.9 at 0.1 m. A dwell at 0.05 m with beta 0 adds no weight; the
        // final 5 mm are excluded; 60 and 120 deg average to 90 with a deviation of 30.
        let r = [
            (0.0, 0.5, 10.0),   // before the window
            (0.0, 0.08, 60.0),  // enters the window: gained 0.42, but progress 0.92 counts
            (0.0, 0.08, 0.0),   // dwell: weight 0
            (0.0, 0.06, 120.0), // gained 0.02
            (0.0, 0.004, 45.0), // final zone: excluded
            (0.0, 0.03, f64::NAN),
        ];
        let a = approach_beta(&r, 1.0);
        let w = (0.42, 0.02);
        let mean = (w.0 * 60.0 + w.1 * 120.0) / (w.0 + w.1);
        assert!((a.mean_deg - mean).abs() < 1e-9, "{a:?}");
        assert!((a.abs_dev_deg - 30.0).abs() < 1e-9, "{a:?}");
        assert_eq!(a.excluded, 2);
        assert!(approach_beta(&r[..1], 1.0).mean_deg.is_nan());
    }
}
