//! One I-VF control period, the same code for the simulator, the command line, the benchmarks
//! and the tests: an immutable [`Controller`] and a preallocated [`Workspace`];
//! [`Controller::step`] runs FK and Jacobian, the guidance layer (eq. 1-5), the [`Scheme`] and
//! the IK back-end ([`Backend`]), configured by [`ControlSettings`].
//!
//! ```
//! use ivf_control::{Backend, ControlSettings, Controller, Scheme, SvfMode};
//! use ivf_guidance::{Guidance, GuidanceParams, Target};
//! use ivf_kinematics::{kuka_lbr_med7_r800, Q7};
//! use nalgebra::Vector3;
//!
//! let robot = kuka_lbr_med7_r800();
//! let target = Target::from_rotation_vector(Vector3::new(0.5, 0.1, 0.6), Vector3::new(0.0, 0.5, 0.0));
//! let guidance = Guidance::new(GuidanceParams::default(), &Vector3::new(0.4, 0.0, 0.8), target)?;
//! let c = Controller::new(&robot, guidance, Scheme::Ivf, Backend::QP_GOLDFARB_IDNANI, ControlSettings::default())?;
//! let mut ws = c.workspace();
//! let q = Q7::from_column_slice(&[0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]);
//! let out = c.step(&mut ws, &q, &Vector3::new(5.0, 0.0, -2.0), &Vector3::zeros(), SvfMode::Translate)?;
//! assert!(out.qdot.iter().all(|v| v.is_finite()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod backend;
pub mod clock;
pub mod controller;
#[cfg(feature = "fault-injection")]
pub mod fault;
pub mod inspect;
pub mod report;
pub mod safety;
pub mod scheme;
pub mod settings;
pub mod solver_settings;

pub use backend::{Backend, Unavailable, UnknownBackend};
pub use clock::{Reading, StepClock};
pub use controller::{
    start_pose, ControlError, ControlOutput, Controller, SafetyReport, StepError, Workspace,
    MAX_FORCE, MAX_TORQUE,
};
pub use report::{ReportValue, StepReport};
pub use safety::SafetySettings;
pub use scheme::{Scheme, SvfMode};
pub use settings::{ControlSettings, SettingsFileError};
pub use solver_settings::SolverSettings;
