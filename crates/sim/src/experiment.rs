//! Experiments as data: a TOML file names the schemes, the subjects, the start configuration,
//! the target (by path length, rotation and initial beta), the success thresholds and any
//! overrides of the operator population, guidance parameters and control settings (`[loop]`,
//! `[safety]`, `[ik]`, `[beta]`, `[solver.*]`, as [`ControlSettings`]).

use crate::operator::Population;
use ivf_control::Scheme;
use ivf_control::{ControlSettings, SafetySettings, SolverSettings};
use ivf_guidance::{GuidanceParams, Target};
use ivf_ik::{BetaTermSettings, IkSettings, LoopSettings};
use ivf_kinematics::{so3, Robot7, Q7};
use ivf_results::{Design, Invalid};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The target, relative to the TCP pose at `q0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Direction from the start to the target position (base frame; normalised).
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub direction: [f64; 3],
    /// Path length, start to target (m).
    pub distance_m: f64,
    /// Rotation from the start to the target orientation (deg).
    pub rotation_deg: f64,
    /// Initial beta: angle between the rotation axis and the direction (deg).
    pub beta0_deg: f64,
    /// A vector that, with `direction`, spans the plane of the rotation axis (default: base z).
    #[serde(default = "default_hint")]
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub axis_hint: [f64; 3],
}

fn default_hint() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// When a trial counts as a success (true errors at the end, no time-out).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Success {
    /// Largest final position error (mm).
    pub position_mm: f64,
    /// Largest final orientation error (deg).
    pub orientation_deg: f64,
}

/// The arm of an experiment: a robot file (`.toml` modified DH or `.urdf`), relative paths taken
/// from the experiment file's folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Robot file.
    pub file: std::path::PathBuf,
    /// URDF base link (default: the root).
    #[serde(default)]
    pub base: Option<String>,
    /// URDF tip link, the TCP (default: the single leaf below the base).
    #[serde(default)]
    pub tip: Option<String>,
}

/// An experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name (output file stem).
    pub name: String,
    /// What it reproduces.
    #[serde(default)]
    pub description: String,
    /// Schemes compared.
    pub schemes: Vec<Scheme>,
    /// Subjects drawn from the population.
    pub subjects: usize,
    /// Trials per subject and scheme.
    pub trials: usize,
    /// Seed of the subject draws and of every trial's noise.
    pub seed: u64,
    /// Time-out per trial (s).
    pub timeout_s: f64,
    /// Start configuration (rad).
    #[serde(deserialize_with = "ivf_kinematics::strict::array")]
    pub q0: [f64; 7],
    /// Target.
    pub target: TargetSpec,
    /// Success thresholds.
    pub success: Success,
    /// The paper's reported figures for this experiment, printed beside ours.
    #[serde(default)]
    pub paper: Vec<String>,
    /// The paper's claims as tests on the rows (`ivf sweep verdicts` judges them over seeds
    /// and parameter levels).
    #[serde(default)]
    pub claims: Vec<ivf_results::claim::Claim>,
    /// Operator population (defaults: `docs/operator-model.md`).
    #[serde(default)]
    pub operator: Population,
    /// Guidance parameter overrides.
    #[serde(default)]
    pub guidance: GuidanceParams,
    /// Control loop timing overrides.
    #[serde(default, rename = "loop")]
    pub control_loop: LoopSettings,
    /// Safety layer overrides.
    #[serde(default)]
    pub safety: SafetySettings,
    /// Back-end formulation overrides.
    #[serde(default)]
    pub ik: IkSettings,
    /// Beta term overrides.
    #[serde(default)]
    pub beta: BetaTermSettings,
    /// QP solver settings overrides.
    #[serde(default)]
    pub solver: SolverSettings,
    /// The arm (default: the KUKA LBR Med 7 R800 preset).
    #[serde(default)]
    pub robot: Option<RobotSpec>,
    /// The IK back-end of every trial (default: `ivf experiment --backend`, else
    /// qp-goldfarb-idnani); a sweep may vary it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backend: Option<ivf_control::Backend>,
    /// The folder relative robot paths are taken from (the experiment file's; not in the file).
    #[serde(skip)]
    pub source_dir: Option<std::path::PathBuf>,
}

/// A rejected experiment file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("experiment {source_name}: {message}")]
pub struct ExperimentError {
    /// File or built-in name.
    pub source_name: String,
    /// What is wrong, naming the field.
    pub message: String,
}

/// Most subjects, and most trials per subject.
pub const MAX_COUNT: usize = 10_000;
/// Most trials in one experiment (schemes x subjects x trials).
pub const MAX_TRIALS: usize = 100_000;
/// Longest trial (s).
pub const MAX_TIMEOUT_S: f64 = 3600.0;
/// Most control steps of one trial (`timeout_s / ik.period`): an hour at 1 kHz. A trial keeps a
/// few numbers per step in memory; the bound keeps that under about 100 MB a trial.
pub const MAX_STEPS_PER_TRIAL: f64 = 3.6e6;
/// Most bytes of recorded trajectories an experiment may hold (upper bound: every trial running
/// to its time-out).
pub const MAX_TRAJECTORY_BYTES: f64 = 8.0 * (1u64 << 30) as f64;

/// The built-in experiments: `exp1` (invisible target, I-VF vs S-VF) and `exp2` (puzzle
/// placement, I-VF vs VF vs Adm), from `experiments/`.
pub const BUILTIN: [(&str, &str); 2] = [
    ("exp1", include_str!("../../../experiments/exp1.toml")),
    ("exp2", include_str!("../../../experiments/exp2.toml")),
];

impl Experiment {
    /// Parse and validate experiment text; `source_name` names it in errors.
    pub fn from_toml_str(
        text: &str,
        source_name: &str,
        robot: &Robot7,
    ) -> Result<Self, ExperimentError> {
        let err = |message: String| ExperimentError {
            source_name: source_name.into(),
            message,
        };
        let e = Self::parse(text).map_err(|e| err(e.0))?;
        e.validate(robot).map_err(|e| err(e.0))?;
        Ok(e)
    }

    /// A built-in experiment by name, or a file, with the arm it names (checked against it).
    pub fn load_with_robot(name_or_path: &str) -> Result<(Self, Robot7), ExperimentError> {
        let err = |message: String| ExperimentError {
            source_name: name_or_path.into(),
            message,
        };
        let (text, dir) = match BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            Some((_, text)) => (text.to_string(), None),
            None => {
                let path = Path::new(name_or_path);
                let text = ivf_kinematics::input_file::read_text(path).map_err(|e| {
                    err(format!(
                        "not a built-in experiment (exp1, exp2, paper) and not a readable file ({e})"
                    ))
                })?;
                (text, path.parent().map(Path::to_path_buf))
            }
        };
        Self::from_toml_with_robot(&text, name_or_path, dir)
    }

    /// Parse experiment text whose relative robot paths are taken from `source_dir`, load the
    /// arm it names and validate it against that arm; `source_name` names it in errors.
    pub fn from_toml_with_robot(
        text: &str,
        source_name: &str,
        source_dir: Option<std::path::PathBuf>,
    ) -> Result<(Self, Robot7), ExperimentError> {
        let err = |message: String| ExperimentError {
            source_name: source_name.into(),
            message,
        };
        let mut e = Self::parse(text).map_err(|e| err(e.0))?;
        e.source_dir = source_dir;
        let robot = e.load_robot().map_err(|e| err(e.0))?;
        e.validate(&robot).map_err(|e| err(e.0))?;
        Ok((e, robot))
    }

    /// The arm this experiment names: its robot file, or the KUKA preset.
    pub fn load_robot(&self) -> Result<Robot7, Invalid> {
        let Some(spec) = &self.robot else {
            return Ok(ivf_kinematics::kuka_lbr_med7_r800());
        };
        let path = match &self.source_dir {
            Some(d) if spec.file.is_relative() => d.join(&spec.file),
            _ => spec.file.clone(),
        };
        let chain = ivf_kinematics::UrdfChain {
            base: spec.base.clone(),
            tip: spec.tip.clone(),
        };
        Robot7::from_path(&path, &chain).map_err(|e| Invalid(format!("robot.file: {e}")))
    }

    /// A built-in experiment by name, or a file, checked against `robot`.
    pub fn load(name_or_path: &str, robot: &Robot7) -> Result<Self, ExperimentError> {
        if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::from_toml_str(text, name_or_path, robot);
        }
        let text = ivf_kinematics::input_file::read_text(Path::new(name_or_path)).map_err(|e| {
            ExperimentError {
                source_name: name_or_path.into(),
                message: format!(
                    "not a built-in experiment (exp1, exp2, paper) and not a readable file ({e})"
                ),
            }
        })?;
        Self::from_toml_str(&text, name_or_path, robot)
    }

    /// The file's text as an experiment (errors by line and column, the line not quoted).
    fn parse(text: &str) -> Result<Self, Invalid> {
        ivf_control::settings::from_toml_checked(text).map_err(|e| Invalid(e.to_string()))
    }

    /// The control settings of every trial.
    pub fn control(&self) -> ControlSettings {
        ControlSettings {
            control_loop: self.control_loop.clone(),
            safety: self.safety.clone(),
            ik: self.ik.clone(),
            beta: self.beta.clone(),
            solver: self.solver.clone(),
        }
    }

    /// Trials of a run: schemes x subjects x trials.
    pub fn trial_count(&self) -> usize {
        self.schemes.len() * self.subjects * self.trials
    }

    /// Control steps of a trial that runs to its time-out.
    pub fn steps_per_trial(&self) -> f64 {
        (self.timeout_s / self.control_loop.period).ceil()
    }

    /// Upper bound of the bytes that recording every trial's trajectory takes.
    pub fn trajectory_bytes_bound(&self) -> f64 {
        let trials = self.trial_count() as f64;
        trials * self.steps_per_trial() * std::mem::size_of::<ivf_results::TrajectoryRow>() as f64
    }

    /// Check every field (also after command-line overrides); the error names the field.
    pub fn validate(&self, robot: &Robot7) -> Result<(), Invalid> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Invalid(format!(
                    "{field} = {}: expected a finite number > 0",
                    ivf_kinematics::show(v)
                )))
            }
        };
        // The name becomes file names in the output folder: a plain word only.
        let n = &self.name;
        if n.is_empty()
            || n.len() > 64
            || n.starts_with('.')
            || !n
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        {
            return Err(Invalid(format!(
                "name = {n:?}: expected 1 to 64 letters, digits, '-', '_' or '.', not starting with '.'"
            )));
        }
        if self.schemes.is_empty() {
            return Err(Invalid(
                "schemes = []: expected at least one of ivf, svf, vf, adm, ivf-nobeta, ivf-nobeta-wait".into(),
            ));
        }
        for (i, sc) in self.schemes.iter().enumerate() {
            if self.schemes[..i].contains(sc) {
                return Err(Invalid(format!(
                    "schemes: {sc} is listed twice; expected each scheme at most once"
                )));
            }
        }
        if self.schemes.iter().any(Scheme::waits_as_ivf) && !self.schemes.contains(&Scheme::Ivf) {
            return Err(Invalid(
                "schemes: ivf-nobeta-wait waits as long as its I-VF partner; expected ivf among the schemes too".into(),
            ));
        }
        for (k, c) in self.claims.iter().enumerate() {
            c.validate(k, &self.schemes)?;
        }
        for (field, v) in [("subjects", self.subjects), ("trials", self.trials)] {
            if !(1..=MAX_COUNT).contains(&v) {
                return Err(Invalid(format!("{field} = {v}: expected 1 to {MAX_COUNT}")));
            }
        }
        let jobs = self.trial_count();
        if jobs > MAX_TRIALS {
            return Err(Invalid(format!(
                "{} schemes x {} subjects x {} trials = {jobs} trials: expected at most {MAX_TRIALS}",
                self.schemes.len(),
                self.subjects,
                self.trials
            )));
        }
        pos("timeout_s", self.timeout_s)?;
        if self.timeout_s > MAX_TIMEOUT_S {
            return Err(Invalid(format!(
                "timeout_s = {}: expected at most {MAX_TIMEOUT_S} s per trial",
                ivf_kinematics::show(self.timeout_s)
            )));
        }
        self.control()
            .validate()
            .map_err(|e| Invalid(e.to_string()))?;
        let steps = self.steps_per_trial();
        if steps > MAX_STEPS_PER_TRIAL {
            return Err(Invalid(format!(
                "timeout_s / loop.period = {} / {} = {} control steps per trial: expected at most {}",
                ivf_kinematics::show(self.timeout_s),
                ivf_kinematics::show(self.control_loop.period),
                ivf_kinematics::show(steps),
                ivf_kinematics::show(MAX_STEPS_PER_TRIAL)
            )));
        }
        let q = Q7::from(self.q0);
        robot
            .check_limits(&q)
            .map_err(|e| Invalid(format!("q0: {e}")))?;
        let t = &self.target;
        let d = Vector3::from(t.direction);
        if !(d.iter().all(|x| x.is_finite()) && d.norm() > 1e-9) {
            return Err(Invalid(format!(
                "target.direction = [{}]: expected a non-zero finite vector",
                t.direction.map(ivf_kinematics::show).join(", ")
            )));
        }
        if !(t.distance_m.is_finite() && (1e-3..=3.0).contains(&t.distance_m)) {
            return Err(Invalid(format!(
                "target.distance_m = {}: expected 0.001 to 3 m (the cone needs the target away from the start; the arm reaches 1.3 m)",
                ivf_kinematics::show(t.distance_m)
            )));
        }
        if !(t.rotation_deg.is_finite() && t.rotation_deg > 0.0 && t.rotation_deg < 180.0) {
            return Err(Invalid(format!(
                "target.rotation_deg = {}: expected an angle in (0, 180)",
                ivf_kinematics::show(t.rotation_deg)
            )));
        }
        if !(t.beta0_deg.is_finite() && (0.0..=180.0).contains(&t.beta0_deg)) {
            return Err(Invalid(format!(
                "target.beta0_deg = {}: expected an angle in [0, 180]",
                ivf_kinematics::show(t.beta0_deg)
            )));
        }
        let h = Vector3::from(t.axis_hint);
        if !(h.iter().all(|x| x.is_finite()) && d.normalize().cross(&h).norm() > 1e-6) {
            return Err(Invalid(format!(
                "target.axis_hint = [{}]: expected a finite vector not parallel to target.direction",
                t.axis_hint.map(ivf_kinematics::show).join(", ")
            )));
        }
        pos("success.position_mm", self.success.position_mm)?;
        pos("success.orientation_deg", self.success.orientation_deg)?;
        self.operator.validate()?;
        self.guidance
            .validate()
            .map_err(|e| Invalid(format!("guidance: {e}")))?;
        Ok(())
    }

    /// Start configuration.
    pub fn q0(&self) -> Q7 {
        Q7::from(self.q0)
    }

    /// The set-up of one trial of this experiment.
    pub fn trial_setup(
        &self,
        robot: &Robot7,
        scheme: Scheme,
        backend: ivf_control::Backend,
        record: crate::trial::Record,
    ) -> crate::trial::TrialSetup {
        crate::trial::TrialSetup {
            scheme,
            backend,
            control: self.control(),
            guidance: self.guidance.clone(),
            q0: self.q0(),
            target: self.target_pose(robot),
            timeout_s: self.timeout_s,
            success: (
                self.success.position_mm * 1e-3,
                self.success.orientation_deg.to_radians(),
            ),
            record,
            contact_duration: None,
        }
    }

    /// The target pose from the TCP pose at `q0`.
    pub fn target_pose(&self, robot: &Robot7) -> Target {
        let tcp = ivf_control::start_pose(robot, &self.q0());
        let t = &self.target;
        let eta = Vector3::from(t.direction).normalize();
        let hint = Vector3::from(t.axis_hint);
        let side = (hint - eta * eta.dot(&hint)).normalize();
        let b = t.beta0_deg.to_radians();
        let axis = eta * b.cos() + side * b.sin();
        Target {
            position: tcp.translation + eta * t.distance_m,
            rotation: so3::exp(&(axis * t.rotation_deg.to_radians())) * tcp.rotation,
        }
    }

    /// The beta range the cone allows (deg): the null-space motion moves the TCP only inside
    /// the cone, so `eta_g` stays within phi of the cone axis and beta within `beta0 +- phi`
    /// (for a target rotation axis that stays put; rotating the tool about another axis moves
    /// it).
    pub fn reachable_beta(&self) -> (f64, f64) {
        let (b0, phi) = (self.target.beta0_deg, self.guidance.cone_half_angle_deg);
        ((b0 - phi).max(0.0), (b0 + phi).min(180.0))
    }

    /// What the summaries need of this experiment, its settings described in a few lines.
    pub fn design(&self) -> Design {
        let (lo, hi) = self.reachable_beta();
        let op = &self.operator;
        let r = op.grip_offset.map(|x| x.mean * 1e3);
        Design {
            name: self.name.clone(),
            description: self.description.clone(),
            subjects: self.subjects,
            trials: self.trials,
            seed: self.seed,
            schemes: self.schemes.clone(),
            timeout_s: self.timeout_s,
            claims: self.claims.clone(),
            paper: self.paper.clone(),
            settings: vec![
                format!(
                    "cone phi = {} deg, beta0 = {} deg, beta rule {}, mu rule {}: inside the cone beta stays in [{lo:.0}, {hi:.0}] deg{}",
                    self.guidance.cone_half_angle_deg,
                    self.target.beta0_deg,
                    self.beta.rule,
                    self.beta.mu_rule,
                    if (lo..=hi).contains(&90.0) { "" } else { " (90 deg is not reachable)" }
                ),
                format!(
                    "operator: grip {} (r_grip mean ({:.0}, {:.0}, {:.0}) mm in the TCP frame, compensation {}), push {}, S-VF rotation mode {}",
                    op.grip,
                    r[0],
                    r[1],
                    r[2],
                    op.grip_compensation.mean,
                    op.push,
                    self.guidance.svf_rotate
                ),
            ],
        }
    }
}

/// An experiment file refused is an input error of the command that read it.
impl From<ExperimentError> for ivf_results::Error {
    fn from(e: ExperimentError) -> Self {
        ivf_results::Error::refused_above(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_guidance::beta::beta;
    use ivf_kinematics::kuka_lbr_med7_r800;
    use ivf_kinematics::KinematicsData;

    #[test]
    fn builtin_targets_have_the_stated_geometry() {
        // Checked with nalgebra's axis-angle, not with the so3 maps that built the target.
        let robot = kuka_lbr_med7_r800();
        for (name, _) in BUILTIN {
            let e = Experiment::load(name, &robot).unwrap();
            let mut kin = KinematicsData::new(&robot);
            robot.forward_kinematics(&e.q0(), &mut kin);
            let t = e.target_pose(&robot);
            let rel = nalgebra::Rotation3::from_matrix_unchecked(
                t.rotation * kin.tcp.rotation.transpose(),
            );
            let (axis, angle) = rel.axis_angle().unwrap();
            let to = t.position - kin.tcp.translation;
            let beta0 = axis.dot(&to.normalize()).acos().to_degrees();
            assert!(
                (beta0 - e.target.beta0_deg).abs() < 1e-9,
                "{name}: beta0 {beta0}"
            );
            assert!(
                (angle.to_degrees() - e.target.rotation_deg).abs() < 1e-9,
                "{name}"
            );
            assert!((to.norm() - e.target.distance_m).abs() < 1e-12, "{name}");
            // And our beta agrees.
            let b = beta(&kin.tcp, &t).unwrap().beta.to_degrees();
            assert!((b - beta0).abs() < 1e-9, "{name}: {b} vs {beta0}");
        }
    }

    #[test]
    fn bad_files_name_the_field() {
        let robot = kuka_lbr_med7_r800();
        let base = BUILTIN[1].1;
        let cases = [
            ("subjects = 10", "subjects = 0", "subjects"),
            ("beta0_deg = 54.0", "beta0_deg = 200.0", "target.beta0_deg"),
            (
                "distance_m = 0.55",
                "distance_m = -1.0",
                "target.distance_m",
            ),
            ("timeout_s = 60.0", "timeout_s = 60.0\nbogus = 1", "bogus"),
            (
                "schemes = [\"ivf\", \"vf\", \"adm\", \"ivf-nobeta\", \"ivf-nobeta-wait\"]",
                "schemes = [\"ivf\", \"magic\"]",
                "magic",
            ),
            ("q0 = [-0.5,", "q0 = [-3.5,", "q0"),
            (
                "name = \"exp2\"",
                "name = \"../../x\"",
                "name = \"../../x\"",
            ),
            ("name = \"exp2\"", "name = \"/tmp/x\"", "name"),
            ("name = \"exp2\"", "name = \"\"", "name = \"\""),
            ("name = \"exp2\"", "name = \"a/b\"", "name = \"a/b\""),
            (
                "schemes = [\"ivf\", \"vf\", \"adm\", \"ivf-nobeta\", \"ivf-nobeta-wait\"]",
                "schemes = [\"ivf\", \"ivf\"]",
                "ivf is listed twice",
            ),
            (
                "distance_m = 0.55",
                "distance_m = 1e-7",
                "target.distance_m = 1e-7",
            ),
            ("timeout_s = 60.0", "timeout_s = 1e9", "timeout_s = 1e9"),
            ("timeout_s = 60.0", "timeout_s = 1e20", "timeout_s = 1e20"),
            ("timeout_s = 60.0", "timeout_s = 1e308", "timeout_s = 1e308"),
            (
                "subjects = 10",
                "subjects = 1000000000000",
                "subjects = 1000000000000",
            ),
            ("trials = 3", "trials = 10000", "trials = 500000 trials"),
            (
                "scheme = \"adm\"\nagainst = \"ivf\"\nexpect = \"higher\"",
                "scheme = \"svf\"\nagainst = \"ivf\"\nexpect = \"higher\"",
                "claims[1] (\"time: Adm longer than I-VF\"): scheme svf is not among",
            ),
            (
                "range = [85.14, 91.06]",
                "range = [91.0, 85.0]",
                "range = [91, 85]: expect",
            ),
        ];
        for (from, to, needle) in cases {
            assert!(base.contains(from), "{from}");
            let e =
                Experiment::from_toml_str(&base.replacen(from, to, 1), "t", &robot).unwrap_err();
            assert!(e.to_string().contains(needle), "{needle}: {e}");
        }
    }
}
