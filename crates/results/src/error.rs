//! Errors by cause: what the user gave (exit code 2) apart from what the machine refused
//! (a full disk, a permission: exit code 1).

use std::path::{Path, PathBuf};

/// An error of a workbench command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input is wrong: a value, a file, an option, an output folder that may not be
    /// replaced. The text names the offending value and what was expected.
    #[error("{what}")]
    Input {
        /// What is wrong and what was expected.
        what: String,
    },
    /// A lower crate refused its input (a robot file, a setting, a state, a problem file, a
    /// value of an experiment): the cause, kept as it is.
    #[error(transparent)]
    Refused(#[from] Refused),
    /// What an error happened in: `context: cause`, the cause kept.
    #[error("{context}: {source}")]
    Context {
        /// Where (an option, a file, a field).
        context: String,
        /// The cause.
        #[source]
        source: Box<Error>,
    },
    /// Another run holds the output folder's lock (exit code 2, as an input error: choose
    /// another folder or wait); a sweep run counts such a cell as taken, not failed.
    #[error("{what}")]
    Busy {
        /// Which folder and who holds it.
        what: String,
    },
    /// The command ran but produced no result to stand on (every step of a workload refused):
    /// exit code 1, nothing written.
    #[error("{what}")]
    Failed {
        /// What came out and why it is no result.
        what: String,
    },
    /// Reading or writing failed for a reason outside the input (a full disk, a permission).
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done: `write`, `create`, `move`, ...
        action: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// The input errors of the crates below, by crate and kind: each an input error of the command
/// (exit code 2) whose cause a caller can match.
#[derive(Debug, thiserror::Error)]
#[allow(missing_docs)] // Each variant is its cause's type, documented there.
pub enum Refused {
    #[error(transparent)]
    Model(#[from] ivf_kinematics::ModelError),
    #[error(transparent)]
    Guidance(#[from] ivf_guidance::GuidanceError),
    #[error(transparent)]
    Params(#[from] ivf_guidance::params::ParamError),
    #[error(transparent)]
    Cone(#[from] ivf_guidance::cone::ConeError),
    #[error(transparent)]
    Settings(#[from] ivf_ik::SettingsError),
    #[error(transparent)]
    Pinv(#[from] ivf_ik::classical::PinvError),
    #[error(transparent)]
    Control(#[from] ivf_control::ControlError),
    #[error(transparent)]
    Step(#[from] ivf_control::StepError),
    #[error(transparent)]
    Unavailable(#[from] ivf_control::Unavailable),
    #[error(transparent)]
    Problem(#[from] ivf_qp::ProblemError),
    #[error(transparent)]
    ProblemField(#[from] ivf_qp::io::FieldError),
    #[error(transparent)]
    Solver(#[from] ivf_qp::UnknownSolver),
    #[error(transparent)]
    Invalid(#[from] crate::Invalid),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// A crate above this one (the simulator's experiment files).
    #[error(transparent)]
    Above(Box<dyn std::error::Error + Send + Sync>),
}

impl Error {
    /// An input error.
    pub fn input(what: impl Into<String>) -> Self {
        Error::Input { what: what.into() }
    }

    /// An I/O error while doing `action` to `path`.
    pub fn io(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    }

    /// The process exit code of this error: 2 for input, 1 for I/O.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input { .. } | Error::Refused(_) | Error::Busy { .. } => 2,
            Error::Context { source, .. } => source.exit_code(),
            Error::Io { .. } | Error::Failed { .. } => 1,
        }
    }

    /// The same error with `context: ` before it, its cause kept (I/O errors name their path
    /// already and are left as they are).
    pub fn context(self, context: impl std::fmt::Display) -> Self {
        match self {
            Error::Input { what } => Error::Input {
                what: format!("{context}: {what}"),
            },
            io @ Error::Io { .. } => io,
            e => Error::Context {
                context: context.to_string(),
                source: Box::new(e),
            },
        }
    }

    /// An input error of a crate above this one, its cause kept.
    pub fn refused_above(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Error::Refused(Refused::Above(Box::new(e)))
    }
}

/// Check a count option: `--opt v` must lie in `lo..=hi`.
pub fn check_count(opt: &str, v: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::input(format!("--{opt} {v}: expected {lo} to {hi}")))
    }
}

/// Refuse a back-end this build lacks, naming the build that has it.
pub fn require_backend(b: ivf_control::Backend) -> Result<()> {
    b.require().map_err(|e| {
        Error::input(format!(
            "--backend {b}: not in this build (rebuild with -p ivf-cli --features {})",
            e.feature
        ))
    })
}

/// A result of a workbench command.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The lower crates' errors are all about their input (a robot file, a setting, a state).
macro_rules! refused {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Error::Refused(Refused::from(e))
            }
        }
    )*};
}

refused!(
    ivf_kinematics::ModelError,
    ivf_guidance::GuidanceError,
    ivf_guidance::params::ParamError,
    ivf_guidance::cone::ConeError,
    ivf_ik::SettingsError,
    ivf_ik::classical::PinvError,
    ivf_control::ControlError,
    ivf_control::StepError,
    ivf_control::Unavailable,
    ivf_qp::ProblemError,
    ivf_qp::io::FieldError,
    ivf_qp::UnknownSolver,
    crate::Invalid,
    serde_json::Error,
    toml::de::Error,
    csv::Error,
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_follow_the_cause() {
        assert_eq!(Error::input("x").exit_code(), 2);
        let full = std::io::Error::from_raw_os_error(28); // ENOSPC
        let e = Error::io("write", Path::new("/o/a.csv"), full);
        assert_eq!(e.exit_code(), 1);
        let t = e.to_string();
        assert!(t.starts_with("cannot write /o/a.csv: "), "{t}");
        assert_eq!(
            Error::input("bad").context("file f").to_string(),
            "file f: bad"
        );
    }

    #[test]
    fn a_lower_crates_error_keeps_its_cause_through_a_context() {
        let e: Error = serde_json::from_str::<u8>("x").unwrap_err().into();
        assert!(matches!(e, Error::Refused(Refused::Json(_))), "{e:?}");
        assert_eq!(e.exit_code(), 2);
        let shown = e.to_string();
        let c = e.context("manifest.json");
        assert_eq!(c.to_string(), format!("manifest.json: {shown}"));
        assert_eq!(c.exit_code(), 2);
        let source = std::error::Error::source(&c).expect("the cause is kept");
        assert_eq!(source.to_string(), shown);
        assert!(matches!(
            source.downcast_ref::<Box<Error>>().map(|b| &**b),
            Some(Error::Refused(Refused::Json(_)))
        ));
        // A full disk under a context stays an I/O error (exit 1).
        let full = Error::io(
            "write",
            Path::new("/o"),
            std::io::Error::from_raw_os_error(28),
        );
        assert_eq!(full.context("x").exit_code(), 1);
    }

    #[test]
    fn counts_are_bounded_by_name() {
        assert!(check_count("steps", 5, 1, 10).is_ok());
        assert_eq!(
            check_count("steps", 0, 1, 10).unwrap_err().to_string(),
            "--steps 0: expected 1 to 10"
        );
        assert!(check_count("warmup", 11, 0, 10)
            .unwrap_err()
            .to_string()
            .contains("--warmup 11"));
    }
}
