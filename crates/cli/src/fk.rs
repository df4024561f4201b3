//! `ivf fk`: TCP pose and Jacobian at a joint configuration.

use crate::input::{parse_q, RobotArgs};
use clap::Args;
use ivf_kinematics::{conditioning, KinematicsData};
use ivf_results::Error;
use serde_json::json;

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
    let mut data = KinematicsData::new(&robot);
    robot.fk_jacobian(&q, &mut data);
    let p = data.tcp.translation;
    let r = data.tcp.rotation;
    let quat = data.tcp.quaternion();
    let j = data.jacobian;
    let rows = |m: &dyn Fn(usize, usize) -> f64, nr: usize, nc: usize| -> Vec<Vec<f64>> {
        (0..nr)
            .map(|i| (0..nc).map(|k| m(i, k)).collect())
            .collect()
    };
    if args.json {
        let v = json!({
            "robot": robot.name,
            "joints": robot.joint_names(),
            "q": q.as_slice(),
            "position": [p.x, p.y, p.z],
            "rotation": rows(&|i, k| r[(i, k)], 3, 3),
            "quaternion_wxyz": [quat.w, quat.i, quat.j, quat.k],
            "jacobian": rows(&|i, k| j[(i, k)], 6, 7),
        });
        return Ok(v.to_string());
    }
    let c = conditioning(&j);
    let mut s = format!("robot: {}\n", robot.name);
    s += &format!("position (m):   [{:+.6}, {:+.6}, {:+.6}]\n", p.x, p.y, p.z);
    s += "rotation:\n";
    for i in 0..3 {
        s += &format!(
            "  [{:+.6}, {:+.6}, {:+.6}]\n",
            r[(i, 0)],
            r[(i, 1)],
            r[(i, 2)]
        );
    }
    s += &format!(
        "quaternion (w, x, y, z): [{:+.6}, {:+.6}, {:+.6}, {:+.6}]\n",
        quat.w, quat.i, quat.j, quat.k
    );
    s += "jacobian (rows vx vy vz wx wy wz, base frame):\n";
    for i in 0..6 {
        let row: Vec<String> = (0..7).map(|k| format!("{:+.5}", j[(i, k)])).collect();
        s += &format!("  [{}]\n", row.join(", "));
    }
    s += &format!(
        "sigma_min: {:.6}  manipulability: {:.6}",
        c.sigma_min, c.manipulability
    );
    Ok(s)
}
