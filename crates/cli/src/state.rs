//! The arguments shared by `ivf inspect` and `ivf step`: a robot state, a fixture and a wrench.

use crate::input::{parse_list, parse_q, RobotArgs};
use clap::Args;
use ivf_guidance::{Guidance, GuidanceParams, Target};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use ivf_results::Error;
use nalgebra::Vector3;
use std::path::PathBuf;

/// Robot state, fixture and operator wrench.
#[derive(Args, Debug, Clone)]
pub struct StateArgs {
    /// Joint positions q1,...,q7 (rad).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Fixture start position p_i: x,y,z (m, base frame).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Target pose: x,y,z (m) and rotation vector rx,ry,rz (rad), base frame.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    /// Operator force fx,fy,fz (N, base frame).
    #[arg(long, allow_hyphen_values = true)]
    pub force: String,
    /// Operator torque tx,ty,tz (N m, base frame).
    #[arg(long, allow_hyphen_values = true)]
    pub torque: String,
    /// Guidance parameter file (TOML); default: the paper's values and (ours) defaults.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Accept joint positions outside the robot's limits.
    #[arg(long)]
    pub allow_outside_limits: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A parsed and checked state.
pub struct State {
    /// The robot.
    pub robot: Robot7,
    /// Joint positions.
    pub q: Q7,
    /// FK and Jacobian at `q`.
    pub kin: KinematicsData<7>,
    /// Guidance layer with its fixture.
    pub guidance: Guidance,
    /// Operator force (N).
    pub force: Vector3<f64>,
    /// Operator torque (N m).
    pub torque: Vector3<f64>,
}

impl StateArgs {
    /// Parse and check every value.
    pub fn parse(&self) -> Result<State, Error> {
        let robot = self.robot.load()?;
        let q = parse_q(&self.q, &robot, self.allow_outside_limits)?;
        let start = Vector3::from(parse_list("start", &self.start, &["x", "y", "z"])?);
        let t = parse_list("target", &self.target, &["x", "y", "z", "rx", "ry", "rz"])?;
        let target = Target::from_rotation_vector(
            Vector3::new(t[0], t[1], t[2]),
            Vector3::new(t[3], t[4], t[5]),
        );
        let force = Vector3::from(parse_list("force", &self.force, &["fx", "fy", "fz"])?);
        let torque = Vector3::from(parse_list("torque", &self.torque, &["tx", "ty", "tz"])?);
        let params = match &self.params {
            Some(p) => GuidanceParams::from_toml_file(p)?,
            None => GuidanceParams::default(),
        };
        let guidance = Guidance::new(params, &start, target).map_err(|e| {
            let from = self
                .params
                .as_ref()
                .map_or(String::new(), |p| format!(" and --params {}", p.display()));
            Error::input(format!("the fixture of --start and --target{from}: {e}"))
        })?;
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(&q, &mut kin);
        Ok(State {
            robot,
            q,
            kin,
            guidance,
            force,
            torque,
        })
    }
}
