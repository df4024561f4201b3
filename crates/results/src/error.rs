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
            Error::Input { .. } | Error::Busy { .. } => 2,
            Error::Io { .. } | Error::Failed { .. } => 1,
        }
    }

    /// The same error with `context: ` before an input error's text (I/O errors name their
    /// path already).
    pub fn context(self, context: impl std::fmt::Display) -> Self {
        match self {
            Error::Input { what } => Error::Input {
                what: format!("{context}: {what}"),
            },
            io => io,
        }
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
macro_rules! input_errors {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Error::input(e.to_string())
            }
        }
    )*};
}

input_errors!(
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
    crate::Invalid,
    serde_json::Error,
    toml::de::Error,
    csv::Error,
    String,
);

impl From<&str> for Error {
    fn from(e: &str) -> Self {
        Error::input(e)
    }
}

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
