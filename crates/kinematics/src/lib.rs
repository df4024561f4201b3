//! Serial-arm kinematics for the I-VF workbench: a robot model as data (modified DH, or joint
//! placements loaded from a URDF),
//! forward kinematics, the geometric Jacobian at the TCP and its conditioning.
//!
//! Model/Data split: a [`Robot`] is immutable; every evaluation writes into a preallocated
//! [`KinematicsData`], so the control loop never allocates.
//!
//! ```
//! assert_eq!(ivf_kinematics::show(1e308), "1e308");
//! assert_eq!(ivf_kinematics::show(0.25), "0.25");
//! use ivf_kinematics::{kuka_lbr_med7_r800, KinematicsData};
//! let kuka = kuka_lbr_med7_r800();
//! let mut data = KinematicsData::new(&kuka);
//! kuka.fk_jacobian(&nalgebra::SVector::<f64, 7>::zeros(), &mut data);
//! assert!((data.tcp.translation.z - 1.266).abs() < 1e-12);
//! ```

mod fk;
mod frame;
pub mod input_file;
mod num;
pub mod placement;
pub mod pose_report;
mod robot;
pub mod so3;
pub mod strict;
mod trig;
mod urdf;

pub use fk::{conditioning, express_in, express_in_to, Conditioning, KinematicsData};
pub use frame::{Frame, XyzRpy};
pub use placement::JointPlacement;
pub use robot::{
    kuka_lbr_med7_r800, Joint, JointFile, LimitViolation, ModelError, Robot, Robot7, RobotFile,
};
pub use urdf::{UrdfChain, CONTINUOUS_LIMIT};

/// A number for messages: plain where that is short, scientific below 1e-4 and from 1e6 on
/// (so 1e308 is not printed with 309 digits), and NaN/inf as such.
pub fn show(v: f64) -> String {
    num::Sig(v).to_string()
}

/// Joint-space vector of the 7-joint arm.
pub type Q7 = nalgebra::SVector<f64, 7>;
