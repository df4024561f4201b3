//! The TCP pose and Jacobian at one configuration (`ivf fk`): one typed report, serialised as
//! JSON or shown as text.

use crate::{conditioning, KinematicsData, Robot7, Q7};
use serde::Serialize;

/// The forward kinematics of a robot at `q`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseReport {
    /// The robot's name.
    pub robot: String,
    /// Its joints' names, base to tip.
    pub joints: Vec<String>,
    /// Joint positions (rad).
    pub q: [f64; 7],
    /// TCP position, base frame (m).
    pub position: [f64; 3],
    /// TCP rotation matrix (rows).
    pub rotation: [[f64; 3]; 3],
    /// TCP orientation as a unit quaternion (w, x, y, z).
    pub quaternion_wxyz: [f64; 4],
    /// Geometric Jacobian, rows `vx vy vz wx wy wz` (base frame), one column a joint.
    pub jacobian: [[f64; 7]; 6],
    /// Smallest singular value of the Jacobian.
    pub sigma_min: f64,
    /// Manipulability (product of the singular values).
    pub manipulability: f64,
}

impl PoseReport {
    /// The report of `robot` at `q`.
    pub fn at(robot: &Robot7, q: &Q7) -> Self {
        let mut data = KinematicsData::new(robot);
        robot.fk_jacobian(q, &mut data);
        let (r, j) = (data.tcp.rotation, data.jacobian);
        let quat = data.tcp.quaternion();
        let c = conditioning(&j);
        PoseReport {
            robot: robot.name.clone(),
            joints: robot.joint_names().iter().map(|s| s.to_string()).collect(),
            q: (*q).into(),
            position: data.tcp.translation.into(),
            rotation: std::array::from_fn(|i| std::array::from_fn(|k| r[(i, k)])),
            quaternion_wxyz: [quat.w, quat.i, quat.j, quat.k],
            jacobian: std::array::from_fn(|i| std::array::from_fn(|k| j[(i, k)])),
            sigma_min: c.sigma_min,
            manipulability: c.manipulability,
        }
    }

    /// The report as text.
    pub fn text(&self) -> String {
        let p = self.position;
        let mut s = format!("robot: {}\n", self.robot);
        s += &format!(
            "position (m):   [{:+.6}, {:+.6}, {:+.6}]\n",
            p[0], p[1], p[2]
        );
        s += "rotation:\n";
        for r in &self.rotation {
            s += &format!("  [{:+.6}, {:+.6}, {:+.6}]\n", r[0], r[1], r[2]);
        }
        let w = self.quaternion_wxyz;
        s += &format!(
            "quaternion (w, x, y, z): [{:+.6}, {:+.6}, {:+.6}, {:+.6}]\n",
            w[0], w[1], w[2], w[3]
        );
        s += "jacobian (rows vx vy vz wx wy wz, base frame):\n";
        for row in &self.jacobian {
            let row: Vec<String> = row.iter().map(|x| format!("{x:+.5}")).collect();
            s += &format!("  [{}]\n", row.join(", "));
        }
        s += &format!(
            "sigma_min: {:.6}  manipulability: {:.6}",
            self.sigma_min, self.manipulability
        );
        s
    }
}
