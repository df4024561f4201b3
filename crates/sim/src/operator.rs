//! Simulated operators: intent toward the target with reaction delay and muscle lag, force
//! saturation, physiological tremor, noisy perception, and the torque that comes with a push
//! through the handle's lever arm. Model and literature: `docs/operator-model.md`.

use ivf_control::{Scheme, SvfMode};
use ivf_kinematics::{so3, Frame};
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A normal distribution `(mean, sd)` of a subject parameter, clipped at `min`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Standard deviation across subjects.
    pub sd: f64,
}

impl Spread {
    const fn new(mean: f64, sd: f64) -> Self {
        Self { mean, sd }
    }

    fn draw<R: Rng>(&self, rng: &mut R, min: f64) -> f64 {
        let n = Normal::new(self.mean, self.sd.max(0.0)).expect("finite sd");
        n.sample(rng).max(min)
    }
}

/// Distributions of the subject parameters (population), with documented defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Population {
    /// Reaction delay of perception (s).
    pub reaction_delay: Spread,
    /// Muscle lag: time constant of the first-order force build-up (s).
    pub muscle_lag: Spread,
    /// Largest force the subject applies (N).
    pub max_force: Spread,
    /// Largest torque (N m).
    pub max_torque: Spread,
    /// Push stiffness: force per metre of remaining distance (N/m).
    pub push_gain: Spread,
    /// Twist stiffness: torque per radian of remaining rotation (N m/rad).
    pub twist_gain: Spread,
    /// Lever arm of the grip on the handle (m): a push `f` brings up to `|f| r` of torque
    /// perpendicular to it.
    pub lever_arm: Spread,
    /// Fraction of an intended torque about the push direction that the wrist delivers.
    pub wrist_efficiency: Spread,
    /// Tremor force amplitude (N, RMS) in the 8-12 Hz band.
    pub tremor_force: Spread,
    /// Error of the perceived target direction (deg, RMS per axis).
    pub direction_noise_deg: Spread,
    /// Error of the perceived rotation axis (deg, RMS per axis): larger than for directions.
    pub axis_noise_deg: Spread,
    /// Weber fraction of perceived distance and angle.
    pub weber: Spread,
    /// Position error (mm) the subject accepts as reached.
    pub stop_position_mm: Spread,
    /// Orientation error (deg) the subject accepts as reached.
    pub stop_orientation_deg: Spread,
    /// Gentle contact force while I-VF's beta settles (N).
    pub gentle_force: Spread,
}

impl Default for Population {
    fn default() -> Self {
        Self {
            reaction_delay: Spread::new(0.20, 0.03),
            muscle_lag: Spread::new(0.06, 0.015),
            max_force: Spread::new(20.0, 4.0),
            max_torque: Spread::new(1.5, 0.3),
            push_gain: Spread::new(120.0, 25.0),
            twist_gain: Spread::new(1.2, 0.25),
            lever_arm: Spread::new(0.08, 0.015),
            wrist_efficiency: Spread::new(0.4, 0.1),
            tremor_force: Spread::new(0.15, 0.05),
            direction_noise_deg: Spread::new(3.0, 1.0),
            axis_noise_deg: Spread::new(12.0, 4.0),
            weber: Spread::new(0.08, 0.02),
            stop_position_mm: Spread::new(1.0, 0.3),
            stop_orientation_deg: Spread::new(1.0, 0.3),
            gentle_force: Spread::new(0.8, 0.2),
        }
    }
}

impl Population {
    /// The same population without noise of any kind (for noise-free trials).
    pub fn noise_free(&self) -> Self {
        let zero = Spread::new(0.0, 0.0);
        Self {
            tremor_force: zero,
            direction_noise_deg: zero,
            axis_noise_deg: zero,
            weber: zero,
            ..self.clone()
        }
    }

    /// Check every spread: finite, non-negative sd.
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("reaction_delay", self.reaction_delay),
            ("muscle_lag", self.muscle_lag),
            ("max_force", self.max_force),
            ("max_torque", self.max_torque),
            ("push_gain", self.push_gain),
            ("twist_gain", self.twist_gain),
            ("lever_arm", self.lever_arm),
            ("wrist_efficiency", self.wrist_efficiency),
            ("tremor_force", self.tremor_force),
            ("direction_noise_deg", self.direction_noise_deg),
            ("axis_noise_deg", self.axis_noise_deg),
            ("weber", self.weber),
            ("stop_position_mm", self.stop_position_mm),
            ("stop_orientation_deg", self.stop_orientation_deg),
            ("gentle_force", self.gentle_force),
        ];
        for (name, s) in all {
            if !(s.mean.is_finite() && s.sd.is_finite() && s.mean >= 0.0 && s.sd >= 0.0) {
                return Err(format!("operator.{name} = {{ mean = {}, sd = {} }}: expected finite mean >= 0 and sd >= 0", s.mean, s.sd));
            }
        }
        Ok(())
    }
}

/// One subject: parameters drawn from a [`Population`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subject {
    /// Reaction delay (s).
    pub reaction_delay: f64,
    /// Muscle lag (s).
    pub muscle_lag: f64,
    /// Force saturation (N).
    pub max_force: f64,
    /// Torque saturation (N m).
    pub max_torque: f64,
    /// N/m.
    pub push_gain: f64,
    /// N m/rad.
    pub twist_gain: f64,
    /// m.
    pub lever_arm: f64,
    /// Fraction.
    pub wrist_efficiency: f64,
    /// N RMS.
    pub tremor_force: f64,
    /// rad RMS.
    pub direction_noise: f64,
    /// rad RMS.
    pub axis_noise: f64,
    /// Fraction.
    pub weber: f64,
    /// m.
    pub stop_position: f64,
    /// rad.
    pub stop_orientation: f64,
    /// N.
    pub gentle_force: f64,
}

impl Subject {
    /// Draw a subject.
    pub fn draw<R: Rng>(pop: &Population, rng: &mut R) -> Self {
        Self {
            reaction_delay: pop.reaction_delay.draw(rng, 0.0),
            muscle_lag: pop.muscle_lag.draw(rng, 0.005),
            max_force: pop.max_force.draw(rng, 2.0),
            max_torque: pop.max_torque.draw(rng, 0.2),
            push_gain: pop.push_gain.draw(rng, 10.0),
            twist_gain: pop.twist_gain.draw(rng, 0.1),
            lever_arm: pop.lever_arm.draw(rng, 0.0),
            wrist_efficiency: pop.wrist_efficiency.draw(rng, 0.05).min(1.0),
            tremor_force: pop.tremor_force.draw(rng, 0.0),
            direction_noise: pop.direction_noise_deg.draw(rng, 0.0).to_radians(),
            axis_noise: pop.axis_noise_deg.draw(rng, 0.0).to_radians(),
            weber: pop.weber.draw(rng, 0.0),
            stop_position: pop.stop_position_mm.draw(rng, 0.05) * 1e-3,
            stop_orientation: pop.stop_orientation_deg.draw(rng, 0.05).to_radians(),
            gentle_force: pop.gentle_force.draw(rng, 0.35),
        }
    }
}

/// Strategy phase of the operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// I-VF: gentle contact while beta settles (the robot moves by itself).
    Settle,
    /// Push (and twist) toward the target; for S-VF, translation only.
    Push,
    /// S-VF: rotation only.
    Rotate,
    /// The operator judges the target reached and lets go.
    Done,
}

/// Slowly varying perception error: a rotation vector following an Ornstein-Uhlenbeck process
/// with stationary RMS `sd` per axis and correlation time `tau` (s).
#[derive(Clone, Copy, Debug)]
struct PerceptionError {
    v: Vector3<f64>,
    sd: f64,
}

impl PerceptionError {
    fn new<R: Rng>(sd: f64, rng: &mut R) -> Self {
        let n = Normal::new(0.0, sd.max(1e-300)).expect("finite");
        Self {
            v: if sd > 0.0 {
                Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng))
            } else {
                Vector3::zeros()
            },
            sd,
        }
    }

    fn step<R: Rng>(&mut self, dt: f64, tau: f64, rng: &mut R) {
        if self.sd == 0.0 {
            return;
        }
        let a = (-dt / tau).exp();
        let s = self.sd * (1.0 - a * a).sqrt();
        let n = Normal::new(0.0, s).expect("finite");
        self.v = self.v * a + Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng));
    }

    fn rotation(&self) -> Matrix3<f64> {
        so3::exp(&self.v)
    }
}

/// Tremor: a sum of sinusoids with random frequencies in 8-12 Hz and random phases, per axis.
#[derive(Clone, Copy, Debug)]
struct Tremor {
    freq: [[f64; 3]; 3],
    phase: [[f64; 3]; 3],
    amplitude: f64,
}

impl Tremor {
    fn new<R: Rng>(amplitude: f64, rng: &mut R) -> Self {
        let mut freq = [[0.0; 3]; 3];
        let mut phase = [[0.0; 3]; 3];
        for a in 0..3 {
            for k in 0..3 {
                freq[a][k] = rng.random_range(8.0..12.0);
                phase[a][k] = rng.random_range(0.0..2.0 * PI);
            }
        }
        Self {
            freq,
            phase,
            amplitude,
        }
    }

    /// Tremor at time `t`: RMS `amplitude` per axis (three unit sinusoids of RMS 1/sqrt(2) each,
    /// scaled by sqrt(2/3)).
    fn at(&self, t: f64) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        for a in 0..3 {
            for k in 0..3 {
                v[a] += (2.0 * PI * self.freq[a][k] * t + self.phase[a][k]).sin();
            }
        }
        v * (self.amplitude * (2.0f64 / 3.0).sqrt())
    }
}

/// Capacity of the delay line (s): longer reaction delays are clipped to it.
pub const MAX_DELAY: f64 = 0.5;

/// A running operator: subject, strategy, and the state of its delays, lag and noise.
#[derive(Clone, Debug)]
pub struct Operator {
    /// The subject.
    pub subject: Subject,
    scheme: Scheme,
    /// Current phase.
    pub phase: Phase,
    delay_steps: usize,
    history: Vec<Frame>,
    head: usize,
    filled: usize,
    force: Vector3<f64>,
    torque: Vector3<f64>,
    dir_err: PerceptionError,
    axis_err: PerceptionError,
    weber_dist: f64,
    weber_angle: f64,
    tremor: Tremor,
    still_time: f64,
    settle_time: f64,
    reached_time: f64,
}

/// What the operator sees of the robot (delayed, noisy) and of the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perceived {
    /// Perceived direction to the target (unit).
    pub direction: Vector3<f64>,
    /// Perceived distance (m).
    pub distance: f64,
    /// Perceived rotation axis to the target orientation (unit; zero when none).
    pub axis: Vector3<f64>,
    /// Perceived remaining rotation (rad).
    pub angle: f64,
}

impl Operator {
    /// An operator of `subject` using `scheme`, with the control period `dt`.
    pub fn new<R: Rng>(subject: Subject, scheme: Scheme, dt: f64, rng: &mut R) -> Self {
        let delay_steps = ((subject.reaction_delay.min(MAX_DELAY) / dt).round() as usize).max(1);
        let n = Normal::new(0.0, 1.0).expect("finite");
        Self {
            subject,
            scheme,
            phase: if scheme == Scheme::Ivf {
                Phase::Settle
            } else {
                Phase::Push
            },
            delay_steps,
            history: vec![Frame::identity(); delay_steps + 1],
            head: 0,
            filled: 0,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            dir_err: PerceptionError::new(subject.direction_noise, rng),
            axis_err: PerceptionError::new(subject.axis_noise, rng),
            weber_dist: 1.0 + subject.weber * n.sample(rng),
            weber_angle: 1.0 + subject.weber * n.sample(rng),
            tremor: Tremor::new(subject.tremor_force, rng),
            still_time: 0.0,
            settle_time: 0.0,
            reached_time: 0.0,
        }
    }

    /// S-VF mode selected by the operator's phase.
    pub fn svf_mode(&self) -> SvfMode {
        if self.phase == Phase::Rotate {
            SvfMode::Rotate
        } else {
            SvfMode::Translate
        }
    }

    fn delayed(&self) -> &Frame {
        if self.filled <= self.delay_steps {
            &self.history[0]
        } else {
            &self.history[(self.head + 1) % self.history.len()]
        }
    }

    /// Perceive the target from the delayed pose.
    fn perceive(&self, target_p: &Vector3<f64>, target_r: &Matrix3<f64>) -> Perceived {
        let pose = self.delayed();
        let d = target_p - pose.translation;
        let dist = d.norm();
        let direction = if dist > 0.0 {
            self.dir_err.rotation() * (d / dist)
        } else {
            Vector3::zeros()
        };
        let g = so3::log(&(target_r * pose.rotation.transpose()));
        let angle = g.norm();
        let axis = if angle > 0.0 {
            self.axis_err.rotation() * (g / angle)
        } else {
            Vector3::zeros()
        };
        Perceived {
            direction,
            distance: dist * self.weber_dist.max(0.0),
            axis,
            angle: angle * self.weber_angle.max(0.0),
        }
    }

    /// One step: observe the TCP pose and speed, return the wrench (N, N m) on the handle.
    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng>(
        &mut self,
        t: f64,
        dt: f64,
        tcp: &Frame,
        tcp_speed: f64,
        target_p: &Vector3<f64>,
        target_r: &Matrix3<f64>,
        rng: &mut R,
    ) -> (Vector3<f64>, Vector3<f64>) {
        // Delay line of observed poses.
        self.head = (self.head + 1) % self.history.len();
        self.history[self.head] = *tcp;
        if self.filled == 0 {
            self.history.iter_mut().for_each(|h| *h = *tcp);
        }
        self.filled += 1;
        self.dir_err.step(dt, 0.5, rng);
        self.axis_err.step(dt, 0.5, rng);
        let p = self.perceive(target_p, target_r);
        let s = self.subject;
        let reached_p = p.distance < s.stop_position;
        let reached_o = p.angle < s.stop_orientation;

        // Strategy.
        self.still_time = if tcp_speed < 0.01 {
            self.still_time + dt
        } else {
            0.0
        };
        match self.phase {
            Phase::Settle => {
                self.settle_time += dt;
                // The robot stops moving by itself once beta has settled (or after 2 s).
                if (self.settle_time > 0.3 && self.still_time > 0.2) || self.settle_time > 2.0 {
                    self.phase = Phase::Push;
                }
            }
            Phase::Push if self.scheme == Scheme::Svf && reached_p => self.phase = Phase::Rotate,
            Phase::Rotate if !reached_p && p.distance > 3.0 * s.stop_position => {
                self.phase = Phase::Push
            }
            _ => {}
        }
        let done = match self.scheme {
            Scheme::Svf => self.phase == Phase::Rotate && reached_o,
            _ => self.phase == Phase::Push && reached_p && reached_o,
        };
        self.reached_time = if done { self.reached_time + dt } else { 0.0 };
        if self.reached_time > 0.2 {
            self.phase = Phase::Done;
        }

        // Intent.
        let (f_cmd, tau_cmd) = match self.phase {
            Phase::Done => (Vector3::zeros(), Vector3::zeros()),
            Phase::Settle => (p.direction * s.gentle_force, Vector3::zeros()),
            Phase::Push | Phase::Rotate => {
                let rotating_only = self.phase == Phase::Rotate;
                let translating_only = self.scheme == Scheme::Svf && !rotating_only;
                let f = if rotating_only || reached_p {
                    Vector3::zeros()
                } else {
                    p.direction * (s.push_gain * p.distance).clamp(s.gentle_force, s.max_force)
                };
                let tau = if translating_only || reached_o {
                    Vector3::zeros()
                } else {
                    let want = p.axis * (s.twist_gain * p.angle).min(s.max_torque);
                    torque_through_grip(&want, &f, s.lever_arm, s.wrist_efficiency, rotating_only)
                };
                (f, tau)
            }
        };
        // Muscle lag, then saturation and tremor.
        let a = (dt / s.muscle_lag).min(1.0);
        self.force += (f_cmd - self.force) * a;
        self.torque += (tau_cmd - self.torque) * a;
        let mut f = self.force;
        if f.norm() > s.max_force {
            f *= s.max_force / f.norm();
        }
        let mut tau = self.torque;
        if tau.norm() > s.max_torque {
            tau *= s.max_torque / tau.norm();
        }
        if self.phase != Phase::Done {
            f += self.tremor.at(t);
            tau += self.tremor.at(t + 17.3) * s.lever_arm;
        }
        (f, tau)
    }
}

/// The torque an operator can put on the handle while pushing with `f`: the part of the wanted
/// torque perpendicular to the push comes from the grip's lever arm (up to `|f| lever_arm`); the
/// rest (about the push direction, or beyond the lever's reach) only through the wrist, at
/// `wrist_efficiency`. With `twist_only` (no push) the whole torque comes from the wrist and grip
/// at a better efficiency (both hands on the handle).
pub fn torque_through_grip(
    want: &Vector3<f64>,
    f: &Vector3<f64>,
    lever_arm: f64,
    wrist_efficiency: f64,
    twist_only: bool,
) -> Vector3<f64> {
    if twist_only {
        return want * (0.5 + 0.5 * wrist_efficiency);
    }
    let fn_ = f.norm();
    if fn_ == 0.0 {
        return want * wrist_efficiency;
    }
    let fhat = f / fn_;
    let along = fhat * fhat.dot(want);
    let perp = want - along;
    let reach = fn_ * lever_arm;
    let pn = perp.norm();
    let from_lever = if pn > reach {
        perp * (reach / pn)
    } else {
        perp
    };
    from_lever + (perp - from_lever + along) * wrist_efficiency
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_torque_is_efficient_only_perpendicular_to_the_push() {
        let f = Vector3::new(10.0, 0.0, 0.0);
        let perp = torque_through_grip(&Vector3::new(0.0, 0.5, 0.0), &f, 0.08, 0.4, false);
        assert!((perp - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
        let along = torque_through_grip(&Vector3::new(0.5, 0.0, 0.0), &f, 0.08, 0.4, false);
        assert!((along - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn tremor_is_in_band_and_of_the_stated_rms() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let tr = Tremor::new(0.2, &mut rng);
        let n = 200_000;
        let rms = ((0..n)
            .map(|k| tr.at(k as f64 * 1e-3).x.powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 0.2).abs() < 0.03, "{rms}");
    }
    use rand::SeedableRng;
}
