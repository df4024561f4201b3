//! Simulated operators: intent toward the target with reaction delay and muscle lag, force
//! saturation, physiological tremor, noisy perception with an absolute floor, one wrist model for
//! every scheme, and the torque `r_grip x f` of a hand that holds the handle at a fixed grip offset.
//! Model and literature: `docs/operator-model.md`.

use ivf_control::{Scheme, SvfMode};
use ivf_guidance::Target;
use ivf_kinematics::{so3, Frame};
use ivf_results::Invalid;
use nalgebra::Vector3;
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

ivf_guidance::option_enum! {
    /// How the hand's push turns into torque at the sensor.
    #[derive(Default)]
    pub enum GripModel {
        /// The hand holds the handle at a fixed offset `r_grip` (TCP frame): the sensor feels the
        /// wrist torque plus `r_grip x f`, of which the subject cancels `grip_compensation`.
        #[default]
        FixedOffset,
        /// The paper's reading of Sec. III-A: a push `f` brings any torque
        /// perpendicular to it, up to `|f| lever_arm`, for free; only the rest goes through the wrist.
        FreeLever,
    }
}

ivf_guidance::option_enum! {
    /// How the subject sets the size of the push.
    #[derive(Default)]
    pub enum PushStrategy {
        /// Force in proportion to the perceived distance: `push_gain * distance`, clamped.
        #[default]
        Distance,
        /// Force adapted until the TCP moves toward the target at a comfortable speed,
        /// `min(comfortable_speed, distance / braking_time)`: the force then depends on the damping
        /// the scheme presents, so effort and work can differ between schemes.
        ComfortableSpeed,
        /// The [`Distance`](Self::Distance) push and the twist paced so that translation and
        /// rotation progress together (people pace a hand-held object's transport so that its
        /// orientation arrives with it): whichever of the two is ahead, by the remaining
        /// fractions of the perceived distance and angle since the push began, is scaled down by
        /// their ratio, the one behind goes at full size. Where the scheme turns the tool along
        /// with the push, the subject's twist shrinks: it lets the scheme do the turning.
        /// (S-VF moves one at a time: its push is the distance push.)
        Coordinated,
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
    /// How a push becomes torque at the sensor.
    pub grip: GripModel,
    /// Grip offset `r_grip` (m) in the TCP frame, per axis: where the hand holds the handle
    /// relative to the point the wrench is measured at ([`GripModel::FixedOffset`]).
    pub grip_offset: [Spread; 3],
    /// Fraction of the grip's lever torque `r_grip x f` the subject cancels with the wrist.
    pub grip_compensation: Spread,
    /// Force (N) per N m of wrist torque that comes with twisting the handle, along a direction
    /// fixed per trial: what drifts the TCP while the subject only twists.
    pub incidental_force: Spread,
    /// S-VF: time (s) to switch mode (let go, press the switch, grip again), without wrench.
    pub mode_switch_s: Spread,
    /// Absolute error of the perceived distance (mm RMS), slowly varying: nobody sees 10 um.
    pub position_floor_mm: Spread,
    /// Absolute error of the perceived remaining rotation (deg RMS), slowly varying.
    pub angle_floor_deg: Spread,
    /// I-VF: the longest the subject keeps the gentle contact waiting for the robot to stop (s).
    pub contact_patience_s: Spread,
    /// How long the subject goes on without perceived progress before it accepts a pose that
    /// the task's tolerance admits (s). (ours)
    pub progress_patience_s: Spread,
    /// How the size of the push is chosen.
    pub push: PushStrategy,
    /// [`PushStrategy::ComfortableSpeed`]: the speed sought (m/s).
    pub comfortable_speed: Spread,
    /// [`PushStrategy::ComfortableSpeed`]: time (s) to the target at which the subject starts to
    /// slow down (desired speed `distance / braking_time` below the comfortable one).
    pub braking_time: Spread,
    /// [`PushStrategy::ComfortableSpeed`]: rate of force change per speed error (N/s per m/s).
    pub speed_adaptation: Spread,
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
            grip: GripModel::FixedOffset,
            grip_offset: [
                Spread::new(0.0, 0.01),
                Spread::new(0.0, 0.01),
                Spread::new(0.08, 0.015),
            ],
            grip_compensation: Spread::new(0.7, 0.15),
            incidental_force: Spread::new(0.5, 0.2),
            mode_switch_s: Spread::new(0.8, 0.2),
            position_floor_mm: Spread::new(0.2, 0.05),
            angle_floor_deg: Spread::new(0.5, 0.15),
            contact_patience_s: Spread::new(5.0, 1.0),
            progress_patience_s: Spread::new(2.0, 0.5),
            push: PushStrategy::Distance,
            comfortable_speed: Spread::new(0.06, 0.015),
            braking_time: Spread::new(0.6, 0.15),
            speed_adaptation: Spread::new(400.0, 100.0),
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
            position_floor_mm: zero,
            angle_floor_deg: zero,
            ..self.clone()
        }
    }

    /// Check every spread: finite, non-negative sd.
    pub fn validate(&self) -> Result<(), Invalid> {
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
            ("grip_compensation", self.grip_compensation),
            ("incidental_force", self.incidental_force),
            ("mode_switch_s", self.mode_switch_s),
            ("position_floor_mm", self.position_floor_mm),
            ("angle_floor_deg", self.angle_floor_deg),
            ("contact_patience_s", self.contact_patience_s),
            ("progress_patience_s", self.progress_patience_s),
            ("comfortable_speed", self.comfortable_speed),
            ("braking_time", self.braking_time),
            ("speed_adaptation", self.speed_adaptation),
        ];
        for (name, s) in all {
            if !(s.mean.is_finite() && s.sd.is_finite() && s.mean >= 0.0 && s.sd >= 0.0) {
                return Err(Invalid(format!("operator.{name} = {{ mean = {}, sd = {} }}: expected finite mean >= 0 and sd >= 0", s.mean, s.sd)));
            }
        }
        // Offsets may be negative; they must be finite and small enough to be a hand on a handle.
        for (k, s) in self.grip_offset.iter().enumerate() {
            if !(s.mean.is_finite() && s.sd.is_finite() && s.mean.abs() <= 0.5 && s.sd >= 0.0) {
                return Err(Invalid(format!("operator.grip_offset[{k}] = {{ mean = {}, sd = {} }}: expected a finite mean within +-0.5 m and sd >= 0", s.mean, s.sd)));
            }
        }
        if self.grip_compensation.mean > 1.0 {
            return Err(Invalid(format!(
                "operator.grip_compensation.mean = {}: expected a fraction in [0, 1]",
                self.grip_compensation.mean
            )));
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
    /// Grip model (from the population).
    pub grip: GripModel,
    /// Grip offset in the TCP frame (m).
    pub grip_offset: Vector3<f64>,
    /// Fraction in [0, 1].
    pub grip_compensation: f64,
    /// N per N m.
    pub incidental_force: f64,
    /// s.
    pub mode_switch: f64,
    /// m RMS.
    pub position_floor: f64,
    /// rad RMS.
    pub angle_floor: f64,
    /// s.
    pub contact_patience: f64,
    /// s.
    pub progress_patience: f64,
    /// Push strategy (from the population).
    pub push: PushStrategy,
    /// m/s.
    pub comfortable_speed: f64,
    /// s.
    pub braking_time: f64,
    /// N/s per m/s.
    pub speed_adaptation: f64,
}

impl Subject {
    /// Draw a subject.
    pub fn draw<R: Rng>(pop: &Population, rng: &mut R) -> Self {
        let s = Self::draw_each(pop, rng);
        // The push is clamped between the two: a gentle contact above the largest force (a
        // population can ask for it) is the largest force.
        Self {
            gentle_force: s.gentle_force.min(s.max_force),
            ..s
        }
    }

    fn draw_each<R: Rng>(pop: &Population, rng: &mut R) -> Self {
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
            // Drawn after the perception and stop parameters, so those keep their values per seed.
            grip: pop.grip,
            grip_offset: Vector3::from_fn(|k, _| pop.grip_offset[k].draw(rng, -0.5).min(0.5)),
            grip_compensation: pop.grip_compensation.draw(rng, 0.0).min(1.0),
            incidental_force: pop.incidental_force.draw(rng, 0.0),
            mode_switch: pop.mode_switch_s.draw(rng, 0.0),
            position_floor: pop.position_floor_mm.draw(rng, 0.0) * 1e-3,
            angle_floor: pop.angle_floor_deg.draw(rng, 0.0).to_radians(),
            contact_patience: pop.contact_patience_s.draw(rng, 0.5),
            push: pop.push,
            comfortable_speed: pop.comfortable_speed.draw(rng, 0.005),
            braking_time: pop.braking_time.draw(rng, 0.05),
            speed_adaptation: pop.speed_adaptation.draw(rng, 10.0),
            // Drawn last, so the parameters before keep their values per seed.
            progress_patience: pop.progress_patience_s.draw(rng, 0.2),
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
    /// S-VF: switching mode (hand off the handle); then the phase in the field `next`.
    Switch,
    /// The operator judges the target reached and lets go.
    Done,
}

/// Correlation time (s) of the slowly varying perception errors. (ours)
const PERCEPTION_TAU_S: f64 = 0.5;
/// Time constant (s) of the operator's sense of the robot's own motion: the averaged velocity,
/// in which the bang-bang rule's +-50 mm/s chatter at 1 kHz cancels. (ours)
pub const MOTION_SENSE_S: f64 = 0.1;
/// The contact phase ends when the sensed own motion of the robot (the TCP velocity less the
/// fixture's response to the push, [`Felt::own_velocity`]) stays below this speed (m/s)... (ours)
pub const SETTLE_SPEED: f64 = 0.01;
/// ...for this long (s), after at least [`SETTLE_MIN_S`]...
pub const SETTLE_HOLD_S: f64 = 0.2;
/// ...(s); or at the latest after the subject's `contact_patience`, counted as a time-out of the
/// phase.
pub const SETTLE_MIN_S: f64 = 0.3;

/// A perceived error counts as progress when it falls below this fraction of the smallest one
/// perceived so far: smaller changes are the perception's own noise. (ours)
pub const PROGRESS_FRACTION: f64 = 0.9;

/// What the hand feels of the robot's motion (one control period late).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Felt {
    /// The TCP's linear velocity (m/s, base frame).
    pub tcp_velocity: Vector3<f64>,
    /// The robot's own motion: the TCP's linear velocity less the fixture's response to the
    /// sensed wrench (`v = f_r / d`, eq. 5), that is, what the beta term adds. The gentle push of
    /// the contact phase moves the TCP too; a person tells the two apart because only the
    /// robot's own motion goes where the hand does not push.
    pub own_velocity: Vector3<f64>,
}

/// A slowly varying perception error: each component follows an Ornstein-Uhlenbeck process with
/// stationary RMS `sd` and correlation time [`PERCEPTION_TAU_S`].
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

    fn step<R: Rng>(&mut self, dt: f64, rng: &mut R) {
        if self.sd == 0.0 {
            return;
        }
        let a = (-dt / PERCEPTION_TAU_S).exp();
        let s = self.sd * (1.0 - a * a).sqrt();
        let n = Normal::new(0.0, s).expect("finite");
        self.v = self.v * a + Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng));
    }

    /// `x` turned by the error (the vector is a rotation vector).
    fn rotate(&self, x: &Vector3<f64>) -> Vector3<f64> {
        so3::rotate(&self.v, x)
    }
}

/// Tremor: a sum of sinusoids with random frequencies in 8-12 Hz and random phases, per axis.
///
/// Evaluated once per control period, each sinusoid is kept as a phasor `(cos, sin)` of its
/// phase and turned by its angle per period: a complex product instead of a `sin` (the nine or
/// eighteen `sin` per step were 6 % of a closed-loop trial). A stream is re-anchored with
/// `sin_cos` every [`TREMOR_REANCHOR_STEPS`] steps and whenever it is not read exactly one period
/// after its last read, so it stays within rounding of the direct sum (test).
#[derive(Clone, Copy, Debug)]
struct Tremor {
    freq: [[f64; 3]; 3],
    phase: [[f64; 3]; 3],
    amplitude: f64,
    /// Control period (s).
    dt: f64,
    /// `(cos, sin)` of each sinusoid's phase advance over one period.
    turn: [[(f64, f64); 3]; 3],
    /// One stream per time offset read: the force's (`t`) and the free lever's (`t + 17.3`).
    streams: [TremorStream; 2],
}

/// The phasors of one [`Tremor`] stream at the time of its last read.
#[derive(Clone, Copy, Debug)]
struct TremorStream {
    /// Time of the last read (NaN before the first).
    t: f64,
    /// `(cos, sin)` of each sinusoid's phase at `t`.
    z: [[(f64, f64); 3]; 3],
    /// Periods turned since the last anchor.
    turned: u32,
}

/// Periods a tremor stream is turned before it is recomputed from `sin_cos` (rounding grows by
/// a few ulp per turn). (ours)
const TREMOR_REANCHOR_STEPS: u32 = 1000;

impl Tremor {
    fn new<R: Rng>(amplitude: f64, dt: f64, rng: &mut R) -> Self {
        let mut freq = [[0.0; 3]; 3];
        let mut phase = [[0.0; 3]; 3];
        for a in 0..3 {
            for k in 0..3 {
                freq[a][k] = rng.random_range(8.0..12.0);
                phase[a][k] = rng.random_range(0.0..2.0 * PI);
            }
        }
        let turn = freq.map(|fa| {
            fa.map(|f| {
                let (s, c) = (2.0 * PI * f * dt).sin_cos();
                (c, s)
            })
        });
        let stream = TremorStream {
            t: f64::NAN,
            z: [[(1.0, 0.0); 3]; 3],
            turned: 0,
        };
        Self {
            freq,
            phase,
            amplitude,
            dt,
            turn,
            streams: [stream; 2],
        }
    }

    /// Tremor at time `t` read through `stream`: RMS `amplitude` per axis (three unit sinusoids
    /// of RMS 1/sqrt(2) each, scaled by sqrt(2/3)).
    fn at(&mut self, stream: usize, t: f64) -> Vector3<f64> {
        if self.amplitude == 0.0 {
            return Vector3::zeros();
        }
        let st = &mut self.streams[stream];
        let next = (t - (st.t + self.dt)).abs() <= 1e-6 * self.dt;
        if next && st.turned < TREMOR_REANCHOR_STEPS {
            for a in 0..3 {
                for k in 0..3 {
                    let ((c, s), (tc, ts)) = (st.z[a][k], self.turn[a][k]);
                    st.z[a][k] = (c * tc - s * ts, s * tc + c * ts);
                }
            }
            st.turned += 1;
        } else {
            for a in 0..3 {
                for k in 0..3 {
                    let (s, c) = (2.0 * PI * self.freq[a][k] * t + self.phase[a][k]).sin_cos();
                    st.z[a][k] = (c, s);
                }
            }
            st.turned = 0;
        }
        st.t = t;
        let v = Vector3::from_fn(|a, _| st.z[a].iter().map(|z| z.1).sum::<f64>());
        v * (self.amplitude * (2.0f64 / 3.0).sqrt())
    }

    /// The direct sum of [`Self::at`], for the tests.
    #[cfg(test)]
    fn direct(&self, t: f64) -> Vector3<f64> {
        let v = Vector3::from_fn(|a, _| {
            (0..3)
                .map(|k| (2.0 * PI * self.freq[a][k] * t + self.phase[a][k]).sin())
                .sum::<f64>()
        });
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
    /// The phase after a [`Phase::Switch`].
    next: Phase,
    delay_steps: usize,
    history: Vec<Frame>,
    head: usize,
    filled: usize,
    force: Vector3<f64>,
    torque: Vector3<f64>,
    dir_err: PerceptionError,
    axis_err: PerceptionError,
    /// Absolute perception errors: x = distance (m), y = angle (rad).
    floor_err: PerceptionError,
    weber_dist: f64,
    weber_angle: f64,
    tremor: Tremor,
    /// Direction of the incidental force that comes with twisting (unit, per trial).
    incidental_dir: Vector3<f64>,
    /// Size of the push under [`PushStrategy::ComfortableSpeed`] (N).
    push_size: f64,
    /// [`PushStrategy::Coordinated`]: the perceived distance (m) and angle (rad) when the push
    /// began, from which translation and rotation progress count.
    push_start: Option<(f64, f64)>,
    /// The sensed own motion: [`Felt::own_velocity`] averaged over [`MOTION_SENSE_S`].
    motion: Vector3<f64>,
    still_time: f64,
    /// The task's tolerance the subject knows: position (m), orientation (rad).
    tolerance: (f64, f64),
    /// The smallest perceived error (relative to the tolerance) of the current phase...
    best_error: f64,
    /// ...and the time since it was perceived (s).
    since_progress: f64,
    settle_time: f64,
    switch_left: f64,
    reached_time: f64,
    /// How long the contact phase lasted (s; 0 for schemes without one).
    pub settle_s: f64,
    /// Whether the contact phase ended at the subject's patience rather than by its criterion.
    pub settle_timed_out: bool,
    /// A contact phase of a given length (s) instead of the subject's own end of it.
    contact_duration: Option<f64>,
    /// S-VF mode switches made.
    pub mode_switches: u32,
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
        let dir_err = PerceptionError::new(subject.direction_noise, rng);
        let axis_err = PerceptionError::new(subject.axis_noise, rng);
        let weber_dist = 1.0 + subject.weber * n.sample(rng);
        let weber_angle = 1.0 + subject.weber * n.sample(rng);
        let tremor = Tremor::new(subject.tremor_force, dt, rng);
        // Drawn after the perception and tremor state, so that state keeps its values per seed. The floor's
        // two components have different scales: draw unit noise and scale per component.
        let floor_err = PerceptionError::new(1.0, rng);
        let incidental_dir = loop {
            let v = Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng));
            if v.norm() > 1e-6 {
                break v.normalize();
            }
        };
        let phase = if scheme.ivf_strategy() {
            Phase::Settle
        } else {
            Phase::Push
        };
        Self {
            subject,
            scheme,
            phase,
            next: phase,
            delay_steps,
            history: vec![Frame::identity(); delay_steps + 1],
            head: 0,
            filled: 0,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            dir_err,
            axis_err,
            floor_err,
            weber_dist,
            weber_angle,
            tremor,
            incidental_dir,
            push_size: subject.gentle_force,
            push_start: None,
            motion: Vector3::zeros(),
            still_time: 0.0,
            tolerance: (subject.stop_position, subject.stop_orientation),
            best_error: f64::INFINITY,
            since_progress: 0.0,
            settle_time: 0.0,
            switch_left: 0.0,
            reached_time: 0.0,
            settle_s: 0.0,
            settle_timed_out: false,
            contact_duration: None,
            mode_switches: 0,
        }
    }

    /// The same operator holding its contact phase for exactly `seconds` (its partner's), by
    /// neither its criterion nor its patience: the wait-matched arm `ivf-nobeta-wait`.
    pub fn with_contact_duration(mut self, seconds: f64) -> Self {
        self.contact_duration = Some(seconds);
        self
    }

    /// The task's tolerance, position (m) and orientation (rad), which the subject accepts a
    /// pose within once it perceives no further progress for its `progress_patience`. Without
    /// it the subject stops only within its own `stop_position` and `stop_orientation`.
    pub fn with_tolerance(mut self, position: f64, orientation: f64) -> Self {
        self.tolerance = (position, orientation);
        self
    }

    /// S-VF mode selected by the operator's phase (during a switch, the mode switched to).
    pub fn svf_mode(&self) -> SvfMode {
        let phase = if self.phase == Phase::Switch {
            self.next
        } else {
            self.phase
        };
        if phase == Phase::Rotate {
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

    /// Perceive the target from the delayed pose: direction and axis turned by the slowly
    /// varying errors, distance and angle scaled by the Weber factors plus the absolute floors.
    fn perceive(&self, target: &Target) -> Perceived {
        let pose = self.delayed();
        let s = &self.subject;
        let d = target.position - pose.translation;
        let dist = d.norm();
        let direction = if dist > 0.0 {
            self.dir_err.rotate(&(d / dist))
        } else {
            Vector3::zeros()
        };
        let g = so3::log(&(target.rotation * pose.rotation.transpose()));
        let angle = g.norm();
        let axis = if angle > 0.0 {
            self.axis_err.rotate(&(g / angle))
        } else {
            Vector3::zeros()
        };
        Perceived {
            direction,
            distance: (dist * self.weber_dist.max(0.0) + s.position_floor * self.floor_err.v.x)
                .max(0.0),
            axis,
            angle: (angle * self.weber_angle.max(0.0) + s.angle_floor * self.floor_err.v.y)
                .max(0.0),
        }
    }

    /// The perceived error of the current phase relative to the task's tolerance (1 at its edge;
    /// NaN in phases without one): position and orientation for simultaneous schemes, only the
    /// one an S-VF mode moves.
    fn relative_error(&self, p: &Perceived) -> f64 {
        let (ep, eo) = (p.distance / self.tolerance.0, p.angle / self.tolerance.1);
        match self.phase {
            Phase::Push if self.scheme == Scheme::Svf => ep,
            Phase::Push => ep.max(eo),
            Phase::Rotate => eo,
            _ => f64::NAN,
        }
    }

    /// A person's stop rule: within the task's tolerance, and no progress perceived for the
    /// subject's `progress_patience` (a smaller error than [`PROGRESS_FRACTION`] of the best).
    fn accepts(&mut self, p: &Perceived, dt: f64) -> bool {
        let e = self.relative_error(p);
        if e.is_nan() {
            self.best_error = f64::INFINITY;
            self.since_progress = 0.0;
            return false;
        }
        if e < PROGRESS_FRACTION * self.best_error {
            self.best_error = e;
            self.since_progress = 0.0;
        } else {
            self.since_progress += dt;
        }
        e <= 1.0 && self.since_progress > self.subject.progress_patience
    }

    /// Begin an S-VF mode switch to `next`: the hand leaves the handle.
    fn switch_to(&mut self, next: Phase) {
        self.phase = Phase::Switch;
        self.next = next;
        self.switch_left = self.subject.mode_switch;
        self.mode_switches += 1;
    }

    /// One step: observe the TCP pose and velocity (m/s), return the wrench (N, N m) at the
    /// TCP, in the base frame.
    pub fn step<R: Rng>(
        &mut self,
        t: f64,
        dt: f64,
        tcp: &Frame,
        felt: &Felt,
        target: &Target,
        rng: &mut R,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let tcp_velocity = &felt.tcp_velocity;
        // Delay line of observed poses.
        self.head = (self.head + 1) % self.history.len();
        self.history[self.head] = *tcp;
        if self.filled == 0 {
            self.history.iter_mut().for_each(|h| *h = *tcp);
        }
        self.filled += 1;
        // The same draws every step, whatever the scheme or phase: paired noise.
        self.dir_err.step(dt, rng);
        self.axis_err.step(dt, rng);
        self.floor_err.step(dt, rng);
        let p = self.perceive(target);
        let s = self.subject;
        let reached_p = p.distance < s.stop_position;
        let reached_o = p.angle < s.stop_orientation;
        self.motion += (felt.own_velocity - self.motion) * (dt / MOTION_SENSE_S).min(1.0);
        let accepted = self.accepts(&p, dt);

        // Strategy.
        self.still_time = if self.motion.norm() < SETTLE_SPEED {
            self.still_time + dt
        } else {
            0.0
        };
        match self.phase {
            Phase::Settle => {
                self.settle_time += dt;
                // The robot stops moving by itself once beta has settled (with the beta term
                // off, at once).
                let settled = self.settle_time > SETTLE_MIN_S && self.still_time > SETTLE_HOLD_S;
                let ends = match self.contact_duration {
                    // The partner's phase ended at the step whose time summed to `d`: the same
                    // sum of the same steps here (half a step of slack for the rounding).
                    Some(d) => self.settle_time >= d - 0.5 * dt,
                    None => settled || self.settle_time > s.contact_patience,
                };
                if ends {
                    self.settle_s = self.settle_time;
                    self.settle_timed_out = self.contact_duration.is_none() && !settled;
                    self.phase = Phase::Push;
                }
            }
            Phase::Push if self.scheme == Scheme::Svf && (reached_p || accepted) => {
                self.switch_to(Phase::Rotate)
            }
            // Back to translation when the position drifts beyond what was accepted.
            Phase::Rotate
                if !reached_p && p.distance > (3.0 * s.stop_position).max(self.tolerance.0) =>
            {
                self.switch_to(Phase::Push)
            }
            Phase::Switch => {
                self.switch_left -= dt;
                if self.switch_left <= 0.0 {
                    self.phase = self.next;
                }
            }
            _ => {}
        }
        let done = match self.scheme {
            Scheme::Svf => self.phase == Phase::Rotate && reached_o,
            _ => self.phase == Phase::Push && reached_p && reached_o,
        };
        self.reached_time = if done { self.reached_time + dt } else { 0.0 };
        // (An S-VF translation it accepts has become a switch to rotation above.)
        let accepts_pose = accepted && matches!(self.phase, Phase::Push | Phase::Rotate);
        if self.reached_time > 0.2 || accepts_pose {
            self.phase = Phase::Done;
        }
        if matches!(self.phase, Phase::Done | Phase::Switch) {
            // Hand off the handle: no wrench, and the next grip builds up from zero.
            self.force = Vector3::zeros();
            self.torque = Vector3::zeros();
            return (Vector3::zeros(), Vector3::zeros());
        }

        // Intent: the force, and the torque the wrist is told to make.
        let r_grip = tcp.rotation * s.grip_offset;
        let (f_cmd, wrist_cmd) = match self.phase {
            Phase::Settle => (p.direction * s.gentle_force, Vector3::zeros()),
            _ => {
                let rotating_only = self.phase == Phase::Rotate;
                let translating_only = self.scheme == Scheme::Svf && !rotating_only;
                // The distance and angle the push and the twist aim at: the whole of each,
                // unless the subject paces the one ahead (`PushStrategy::Coordinated`).
                let (aim_distance, aim_angle) = if self.scheme == Scheme::Svf {
                    (p.distance, p.angle)
                } else {
                    self.pace(&p)
                };
                let f = if rotating_only || reached_p {
                    self.push_size = s.gentle_force;
                    Vector3::zeros()
                } else if aim_distance == 0.0 {
                    // Held back, below the gentle force too, while the rotation catches up.
                    Vector3::zeros()
                } else {
                    p.direction * self.push_size(&p, tcp_velocity, dt)
                };
                let want = if translating_only || reached_o {
                    Vector3::zeros()
                } else {
                    p.axis * (s.twist_gain * aim_angle).min(s.max_torque)
                };
                let wrist = match s.grip {
                    GripModel::FixedOffset => {
                        wrist_torque(&want, &f, &r_grip, s.wrist_efficiency, s.grip_compensation)
                    }
                    GripModel::FreeLever => {
                        torque_through_grip(&want, &f, s.lever_arm, s.wrist_efficiency)
                    }
                };
                (f, wrist)
            }
        };
        // Muscle lag, then saturation.
        let a = (dt / s.muscle_lag).min(1.0);
        self.force += (f_cmd - self.force) * a;
        self.torque += (wrist_cmd - self.torque) * a;
        let mut f = self.force;
        if f.norm() > s.max_force {
            f *= s.max_force / f.norm();
        }
        let mut tau = self.torque;
        if tau.norm() > s.max_torque {
            tau *= s.max_torque / tau.norm();
        }
        // What the hand adds without intent: tremor, and the force that comes with twisting.
        f += self.tremor.at(0, t) + self.incidental_dir * (s.incidental_force * tau.norm());
        let tau = match s.grip {
            GripModel::FixedOffset => tau + r_grip.cross(&f),
            GripModel::FreeLever => tau + self.tremor.at(1, t + 17.3) * s.lever_arm,
        };
        (f, tau)
    }

    /// [`PushStrategy::Coordinated`]: the distance (m) and angle (rad) the push and the twist
    /// aim at, the perceived ones under the other strategies. Progress counts as the remaining
    /// fraction of each since the push began; the one ahead (the smaller fraction) aims at
    /// nothing, it waits until the one behind has caught up, and the one behind aims at the whole.
    fn pace(&mut self, p: &Perceived) -> (f64, f64) {
        if self.subject.push != PushStrategy::Coordinated {
            return (p.distance, p.angle);
        }
        let (d0, a0) = *self.push_start.get_or_insert((p.distance, p.angle));
        // Nothing to pace when either was already within the subject's own stop threshold.
        if d0 <= self.subject.stop_position || a0 <= self.subject.stop_orientation {
            return (p.distance, p.angle);
        }
        if p.distance / d0 < p.angle / a0 {
            (0.0, p.angle)
        } else if p.angle / a0 < p.distance / d0 {
            (p.distance, 0.0)
        } else {
            (p.distance, p.angle)
        }
    }

    /// The size of the push (N) under the subject's [`PushStrategy`].
    fn push_size(&mut self, p: &Perceived, tcp_velocity: &Vector3<f64>, dt: f64) -> f64 {
        let s = &self.subject;
        match s.push {
            PushStrategy::Distance | PushStrategy::Coordinated => {
                (s.push_gain * p.distance).clamp(s.gentle_force, s.max_force)
            }
            PushStrategy::ComfortableSpeed => {
                let want = s.comfortable_speed.min(p.distance / s.braking_time);
                let along = tcp_velocity.dot(&p.direction);
                self.push_size = (self.push_size + s.speed_adaptation * (want - along) * dt)
                    .clamp(s.gentle_force, s.max_force);
                self.push_size
            }
        }
    }
}

/// [`GripModel::FixedOffset`]: the torque the wrist is told to make, `e want - k (r_grip x f)`:
/// the intended net torque at the wrist's efficiency `e`, less the share `k` of the grip's
/// lever torque the subject anticipates and cancels. The sensor then feels this plus the whole
/// `r_grip x f`, so `(1 - k) r_grip x f` of every push turns the tool unintended.
pub fn wrist_torque(
    want: &Vector3<f64>,
    f: &Vector3<f64>,
    r_grip: &Vector3<f64>,
    wrist_efficiency: f64,
    grip_compensation: f64,
) -> Vector3<f64> {
    want * wrist_efficiency - r_grip.cross(f) * grip_compensation
}

/// [`GripModel::FreeLever`]: the part of the wanted torque perpendicular to the push
/// comes from the grip's lever arm (up to `|f| lever_arm`); the rest (about the push direction,
/// or beyond the lever's reach) only through the wrist, at `wrist_efficiency`.
pub fn torque_through_grip(
    want: &Vector3<f64>,
    f: &Vector3<f64>,
    lever_arm: f64,
    wrist_efficiency: f64,
) -> Vector3<f64> {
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
    use nalgebra::Matrix3;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The population's mean subject, without noise or tremor.
    fn mean_subject() -> Subject {
        let pop = Population::default();
        // Every parameter at its mean: draw from a population without spread.
        let zero_sd = |x: Spread| Spread::new(x.mean, 0.0);
        let p = Population {
            reaction_delay: zero_sd(pop.reaction_delay),
            muscle_lag: zero_sd(pop.muscle_lag),
            max_force: zero_sd(pop.max_force),
            max_torque: zero_sd(pop.max_torque),
            push_gain: zero_sd(pop.push_gain),
            twist_gain: zero_sd(pop.twist_gain),
            lever_arm: zero_sd(pop.lever_arm),
            wrist_efficiency: zero_sd(pop.wrist_efficiency),
            stop_position_mm: zero_sd(pop.stop_position_mm),
            stop_orientation_deg: zero_sd(pop.stop_orientation_deg),
            gentle_force: zero_sd(pop.gentle_force),
            grip_offset: pop.grip_offset.map(zero_sd),
            grip_compensation: zero_sd(pop.grip_compensation),
            incidental_force: zero_sd(pop.incidental_force),
            mode_switch_s: zero_sd(pop.mode_switch_s),
            contact_patience_s: zero_sd(pop.contact_patience_s),
            progress_patience_s: zero_sd(pop.progress_patience_s),
            comfortable_speed: zero_sd(pop.comfortable_speed),
            braking_time: zero_sd(pop.braking_time),
            speed_adaptation: zero_sd(pop.speed_adaptation),
            ..pop.noise_free()
        };
        Subject {
            tremor_force: 0.0,
            ..Subject::draw(&p, &mut ChaCha8Rng::seed_from_u64(0))
        }
    }

    /// `steps` operator steps at the pose `tcp`, the robot's motion `felt(k, wrench)` felt a
    /// step later.
    fn run_felt<F: FnMut(usize, &(Vector3<f64>, Vector3<f64>)) -> Felt>(
        op: &mut Operator,
        tcp: &Frame,
        target: &Target,
        steps: usize,
        mut felt: F,
    ) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut now = Felt::default();
        let mut out = Vec::with_capacity(steps);
        for k in 0..steps {
            let w = op.step(k as f64 * 1e-3, 1e-3, tcp, &now, target, &mut rng);
            now = felt(k, &w);
            out.push(w);
        }
        out
    }

    /// [`run_felt`] where all of the TCP velocity `velocity(k, wrench)` is the robot's own.
    fn run<F: FnMut(usize, &(Vector3<f64>, Vector3<f64>)) -> Vector3<f64>>(
        op: &mut Operator,
        tcp: &Frame,
        target: &Target,
        steps: usize,
        mut velocity: F,
    ) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        run_felt(op, tcp, target, steps, |k, w| {
            let v = velocity(k, w);
            Felt {
                tcp_velocity: v,
                own_velocity: v,
            }
        })
    }

    #[test]
    fn free_lever_torque_is_efficient_only_perpendicular_to_the_push() {
        let f = Vector3::new(10.0, 0.0, 0.0);
        let perp = torque_through_grip(&Vector3::new(0.0, 0.5, 0.0), &f, 0.08, 0.4);
        assert!((perp - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
        let along = torque_through_grip(&Vector3::new(0.5, 0.0, 0.0), &f, 0.08, 0.4);
        assert!((along - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_push_at_a_fixed_grip_brings_the_uncancelled_lever_torque() {
        // Only a position error: the subject intends no torque, yet the sensor feels
        // (1 - k) r_grip x f, with r_grip = R (0, 0, 0.08) in the base frame. (Without the
        // incidental force that comes with the wrist's compensating torque.)
        let s = Subject {
            incidental_force: 0.0,
            ..mean_subject()
        };
        let tcp = Frame {
            rotation: so3::exp(&Vector3::new(0.0, 0.6, 0.0)),
            translation: Vector3::zeros(),
        };
        // 12 N of push: its lever torque (<= 0.96 N m) is within the wrist's strength.
        let target = Target {
            position: Vector3::new(0.0, 0.1, 0.0),
            rotation: tcp.rotation,
        };
        let push_held = |s: Subject| {
            let mut op = Operator::new(s, Scheme::Vf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
            run(&mut op, &tcp, &target, 1000, |_, _| Vector3::zeros())
        };
        let w = push_held(s);
        let (f, tau) = w[999];
        assert!(
            f.norm() > 10.0 && f.normalize().dot(&Vector3::y()) > 0.999,
            "{f}"
        );
        let r = tcp.rotation * s.grip_offset;
        let expect = r.cross(&f) * (1.0 - s.grip_compensation);
        assert!(
            (tau - expect).norm() < 1e-3 * expect.norm(),
            "{tau} vs {expect}"
        );
        assert!(tau.norm() > 0.1 && tau.dot(&f).abs() < 1e-9, "{tau}");
        // A subject who cancels all of it feels no torque.
        let full = Subject {
            grip_compensation: 1.0,
            ..s
        };
        let w = push_held(full);
        assert!(w[999].1.norm() < 1e-9, "{}", w[999].1);
    }

    #[test]
    fn the_contact_phase_ends_when_the_net_motion_stops_not_the_chatter() {
        // +-50 mm/s alternating every step (the bang-bang rule's chatter): no net motion, so the
        // phase ends by its criterion at SETTLE_MIN_S; a steady 20 mm/s drift runs to the
        // subject's patience.
        let s = mean_subject();
        let tcp = Frame::identity();
        let target = Target {
            position: Vector3::new(0.3, 0.0, 0.0),
            rotation: Matrix3::identity(),
        };
        let mut op = Operator::new(s, Scheme::Ivf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
        run(&mut op, &tcp, &target, 6000, |k, _| {
            Vector3::y() * if k % 2 == 0 { 0.05 } else { -0.05 }
        });
        assert!(!op.settle_timed_out, "{}", op.settle_s);
        assert!((op.settle_s - SETTLE_MIN_S).abs() < 0.01, "{}", op.settle_s);
        let mut op = Operator::new(s, Scheme::Ivf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
        run(&mut op, &tcp, &target, 6000, |_, _| Vector3::y() * 0.02);
        assert!(op.settle_timed_out && (op.settle_s - s.contact_patience).abs() < 0.01);
    }

    #[test]
    fn the_contact_phase_ignores_the_motion_the_push_causes() {
        // The gentle push moves the TCP at 20 mm/s toward the target (the fixture's response,
        // none of it the robot's own): the phase ends by its criterion at SETTLE_MIN_S; the same
        // TCP speed made by the robot itself, across the push, runs to the patience.
        let s = mean_subject();
        let target = Target {
            position: Vector3::new(0.3, 0.0, 0.0),
            rotation: Matrix3::identity(),
        };
        let settle = |own: Vector3<f64>| {
            let mut op = Operator::new(s, Scheme::Ivf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
            run_felt(&mut op, &Frame::identity(), &target, 6000, |_, _| Felt {
                tcp_velocity: Vector3::x() * 0.02 + own,
                own_velocity: own,
            });
            (op.settle_s, op.settle_timed_out)
        };
        let (t, out) = settle(Vector3::zeros());
        assert!(!out && (t - SETTLE_MIN_S).abs() < 0.01, "{t}");
        let (t, out) = settle(Vector3::y() * 0.02);
        assert!(out && (t - s.contact_patience).abs() < 0.01, "{t}");
    }

    #[test]
    fn a_subject_accepts_a_pose_within_tolerance_once_progress_stops() {
        // The perceived pose hunts 2 mm from the target (no progress): with the task's 5 mm
        // tolerance the subject stops after its progress patience; with only its own 1 mm stop
        // rule it never does; outside the tolerance (8 mm) it goes on.
        let s = Subject {
            weber: 0.0,
            position_floor: 0.0,
            angle_floor: 0.0,
            ..mean_subject()
        };
        let at = |x: f64| Target {
            position: Vector3::new(x, 0.0, 0.0),
            rotation: Matrix3::identity(),
        };
        let stops_after = |op: Operator, x: f64| {
            let mut op = op;
            let w = run(&mut op, &Frame::identity(), &at(x), 6000, |_, _| {
                Vector3::zeros()
            });
            (op.phase == Phase::Done)
                .then(|| w.iter().position(|(f, _)| f.norm() == 0.0).unwrap() as f64 * 1e-3)
        };
        let op = || Operator::new(s, Scheme::Vf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
        let t = stops_after(op().with_tolerance(0.005, 5f64.to_radians()), 0.002).unwrap();
        assert!(
            (t - s.progress_patience).abs() < 0.01,
            "{t} vs {}",
            s.progress_patience
        );
        assert_eq!(stops_after(op(), 0.002), None);
        assert_eq!(stops_after(op().with_tolerance(0.005, 0.1), 0.008), None);
    }

    #[test]
    fn an_svf_mode_switch_lets_go_of_the_handle_for_its_duration() {
        let s = mean_subject();
        let tcp = Frame::identity();
        // At the target position, 30 deg to turn: S-VF switches to rotation at once.
        let rot = so3::exp(&Vector3::new(0.0, 0.0, 30f64.to_radians()));
        let mut op = Operator::new(s, Scheme::Svf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
        let w = run(
            &mut op,
            &tcp,
            &Target {
                position: Vector3::zeros(),
                rotation: rot,
            },
            2000,
            |_, _| Vector3::zeros(),
        );
        assert_eq!(op.mode_switches, 1);
        let off = w
            .iter()
            .take_while(|(f, t)| f.norm() == 0.0 && t.norm() == 0.0)
            .count();
        assert!(
            (off as f64 * 1e-3 - s.mode_switch).abs() < 2e-3,
            "{off} steps without wrench, switch {} s",
            s.mode_switch
        );
        assert_eq!(op.phase, Phase::Rotate);
        assert_eq!(op.svf_mode(), SvfMode::Rotate);
        // Twisting the handle comes with an incidental force.
        let (f, tau) = w[1999];
        assert!(tau.norm() > 0.1, "{tau}");
        assert!(f.norm() > 0.2 * s.incidental_force * tau.norm(), "{f}");
    }

    #[test]
    fn the_perceived_angle_has_an_absolute_floor() {
        // At the target orientation the perceived angle is max(0, floor noise): half the time
        // zero, its mean about 0.4 of the floor's RMS (the mean of a half-normal).
        let s = Subject {
            angle_floor: 0.5f64.to_radians(),
            ..mean_subject()
        };
        let mut op = Operator::new(s, Scheme::Vf, 1e-3, &mut ChaCha8Rng::seed_from_u64(3));
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (mut sum, n) = (0.0, 400_000);
        for _ in 0..n {
            op.floor_err.step(1e-3, &mut rng);
            sum += op
                .perceive(&Target {
                    position: Vector3::zeros(),
                    rotation: Matrix3::identity(),
                })
                .angle;
        }
        let mean = sum / n as f64;
        let expect = s.angle_floor / (2.0 * PI).sqrt();
        assert!(
            s.angle_floor > 0.0 && (mean / expect - 1.0).abs() < 0.25,
            "{mean} vs {expect}"
        );
    }

    #[test]
    fn a_comfortable_speed_operator_pushes_as_hard_as_the_damping_asks() {
        // A plant v = f / D along the push: the subject ends at the comfortable speed, with a
        // force D times it, for either damping.
        let s = Subject {
            push: PushStrategy::ComfortableSpeed,
            grip_compensation: 1.0,
            ..mean_subject()
        };
        let far = Vector3::new(5.0, 0.0, 0.0);
        for damping in [100.0, 250.0] {
            let mut op = Operator::new(s, Scheme::Vf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
            let w = run(
                &mut op,
                &Frame::identity(),
                &Target {
                    position: far,
                    rotation: Matrix3::identity(),
                },
                4000,
                |_, w| w.0 / damping,
            );
            let f = w[3999].0.x;
            assert!(
                (f / damping - s.comfortable_speed).abs() < 0.05 * s.comfortable_speed,
                "D = {damping}: {f} N"
            );
        }
    }

    /// Remaining fractions of distance and angle `(rp, ro)` at each step of `s` guiding a plant
    /// that moves the TCP by `f / 100` and turns it by `tau / 2` (rotation slower than
    /// translation), 0.3 m and 90 deg from the target.
    fn progress(s: Subject, steps: usize) -> Vec<(f64, f64)> {
        let target = Target {
            position: Vector3::new(0.3, 0.0, 0.0),
            rotation: so3::exp(&Vector3::new(0.0, 0.0, PI / 2.0)),
        };
        let mut op = Operator::new(s, Scheme::Vf, 1e-3, &mut ChaCha8Rng::seed_from_u64(1));
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut tcp, mut felt) = (Frame::identity(), Felt::default());
        let mut out = Vec::with_capacity(steps);
        for k in 0..steps {
            let (f, tau) = op.step(k as f64 * 1e-3, 1e-3, &tcp, &felt, &target, &mut rng);
            let v = f / 100.0;
            tcp.translation += v * 1e-3;
            tcp.rotation = so3::exp(&(tau / 2.0 * 1e-3)) * tcp.rotation;
            felt = Felt {
                tcp_velocity: v,
                own_velocity: Vector3::zeros(),
            };
            out.push((
                (target.position - tcp.translation).norm() / 0.3,
                so3::angle_between(&target.rotation, &tcp.rotation) / (PI / 2.0),
            ));
        }
        out
    }

    #[test]
    fn a_coordinating_subject_keeps_translation_and_rotation_progress_together() {
        let base = Subject {
            grip_compensation: 1.0,
            incidental_force: 0.0,
            ..mean_subject()
        };
        let gap = |push| {
            let p = progress(Subject { push, ..base }, 6000);
            // The largest lead of translation over rotation while both are under way.
            p.iter()
                .filter(|(rp, ro)| *rp > 0.05 && *ro > 0.05)
                .map(|(rp, ro)| ro - rp)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let (distance, coordinated) = (gap(PushStrategy::Distance), gap(PushStrategy::Coordinated));
        // Pushing by distance, the TCP arrives well before the tool has turned; paced, the
        // translation waits for the rotation, ahead by what the reaction delay and the muscle
        // lag let it overshoot.
        assert!(distance > 0.4, "distance push: lead {distance}");
        assert!(coordinated < 0.2, "coordinated push: lead {coordinated}");
        // Where the plant turns the tool ahead of the push, it is the twist that eases.
        let mut op = Operator::new(
            Subject {
                push: PushStrategy::Coordinated,
                ..base
            },
            Scheme::Vf,
            1e-3,
            &mut ChaCha8Rng::seed_from_u64(1),
        );
        op.push_start = Some((0.3, PI / 2.0));
        let p = Perceived {
            direction: Vector3::x(),
            distance: 0.24,
            axis: Vector3::z(),
            angle: 0.5 * PI / 2.0,
        };
        // Rotation half done, translation a fifth: the twist waits, the push aims at the whole.
        assert_eq!(op.pace(&p), (0.24, 0.0));
        // Rotation a tenth done, translation 0.3 of the way: the push waits.
        let behind = Perceived {
            distance: 0.21,
            angle: 0.9 * PI / 2.0,
            ..p
        };
        assert_eq!(op.pace(&behind), (0.0, behind.angle));
        // Level: both go on.
        let level = Perceived {
            distance: 0.15,
            angle: 0.5 * PI / 2.0,
            ..p
        };
        assert_eq!(op.pace(&level), (0.15, level.angle));
    }

    #[test]
    fn every_scheme_draws_the_same_noise_per_step() {
        let s = mean_subject();
        let next = |scheme| {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let mut op = Operator::new(s, scheme, 1e-3, &mut rng);
            let rot = so3::exp(&Vector3::new(0.3, 0.0, 0.0));
            for k in 0..500 {
                op.step(
                    k as f64 * 1e-3,
                    1e-3,
                    &Frame::identity(),
                    &Felt::default(),
                    &Target {
                        position: Vector3::new(0.0, 0.001, 0.0),
                        rotation: rot,
                    },
                    &mut rng,
                );
            }
            rng.random::<u64>()
        };
        let v: Vec<u64> = [Scheme::Ivf, Scheme::Svf, Scheme::Vf, Scheme::Adm]
            .map(next)
            .to_vec();
        assert!(v.iter().all(|x| *x == v[0]), "{v:?}");
    }

    #[test]
    fn operator_option_names_agree_on_the_command_line_and_in_files() {
        ivf_guidance::options::assert_serde_names::<GripModel>();
        ivf_guidance::options::assert_serde_names::<PushStrategy>();
    }

    #[test]
    fn a_gentle_force_above_the_largest_force_is_capped_not_a_panic() {
        let pop = Population {
            gentle_force: Spread::new(30.0, 0.0),
            max_force: Spread::new(20.0, 0.0),
            ..Population::default()
        };
        let s = Subject::draw(&pop, &mut ChaCha8Rng::seed_from_u64(0));
        assert_eq!(s.gentle_force, s.max_force);
        for push in [PushStrategy::Distance, PushStrategy::ComfortableSpeed] {
            let mut op = Operator::new(
                Subject { push, ..s },
                Scheme::Vf,
                1e-3,
                &mut ChaCha8Rng::seed_from_u64(1),
            );
            let w = run(
                &mut op,
                &Frame::identity(),
                &Target {
                    position: Vector3::x(),
                    rotation: Matrix3::identity(),
                },
                100,
                |_, _| Vector3::zeros(),
            );
            assert!(w
                .iter()
                .all(|(f, t)| f.iter().chain(t.iter()).all(|x| x.is_finite())));
        }
    }

    #[test]
    fn tremor_is_in_band_and_of_the_stated_rms() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut tr = Tremor::new(0.2, 1e-3, &mut rng);
        let n = 200_000;
        let rms = ((0..n)
            .map(|k| tr.at(0, k as f64 * 1e-3).x.powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 0.2).abs() < 0.03, "{rms}");
    }

    #[test]
    fn turned_tremor_phasors_agree_with_the_direct_sum() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let dt = 1e-3;
        let mut tr = Tremor::new(0.2, dt, &mut rng);
        let mut worst = 0.0f64;
        // Two streams read in step, with gaps (as in an S-VF mode switch) that force re-anchors.
        for k in (0..120_000u32).filter(|k| !(50_000..50_300).contains(k)) {
            let t = f64::from(k) * dt;
            for (stream, offset) in [(0, 0.0), (1, 17.3)] {
                let err = (tr.at(stream, t + offset) - tr.direct(t + offset)).amax();
                worst = worst.max(err);
            }
        }
        // Arguments reach 2 pi 12 Hz 137 s = 1e4 rad, whose own rounding is about 1e-12 rad.
        assert!(worst < 1e-11, "largest difference {worst:e} N");
        assert!(worst > 0.0, "the phasors were not used");
    }
}
