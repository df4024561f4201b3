//! `ivf fk`: TCP pose and Jacobian at a joint configuration.

use crate::input::{parse_q, RobotArgs};
use clap::Args;
use ivf_results::Error;

/// Arguments of `ivf fk`.
#[derive(Args, Debug)]
pub struct FkArgs {
    /// Joint positions q1,...,q7 (rad).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Accept joint positions outside the robot's limits.
    #[arg(long)]
    pub allow_outside_limits: bool,
}

/// Run `ivf fk`.
pub fn run(args: &FkArgs) -> Result<String, Error> {
    let robot = args.robot.load()?;
    let q = parse_q(&args.q, &robot, args.allow_outside_limits)?;
    let report = ivf_kinematics::pose_report::PoseReport::at(&robot, &q);
    Ok(if args.json {
        serde_json::to_string(&report).expect("a pose report serialises")
    } else {
        report.text()
    })
}
