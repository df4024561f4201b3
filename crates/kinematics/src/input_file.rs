//! Files the user names (an experiment, a settings, robot, sweep or workload file): opened only
//! when they are regular files, read whole up to a bound, and quoted in errors only by line,
//! column and the offending key or value.
//!
//! A FIFO, a device or a folder given as an input would block the reader or flood it; the open
//! itself does not block (`O_NONBLOCK`) and the kind is taken from the opened file, so nothing
//! can be swapped in between the check and the read.

use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// Largest input file read (bytes): far above any robot, experiment or sweep file.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Why an input file could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputFileError {
    /// Not a regular file (a FIFO, socket, device or folder).
    #[error("{path}: is {kind}, expected a regular file")]
    NotRegular {
        /// The path as given.
        path: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// Larger than [`MAX_INPUT_BYTES`].
    #[error("{path}: {bytes} bytes, expected at most {MAX_INPUT_BYTES} for an input file")]
    TooLarge {
        /// The path as given.
        path: String,
        /// Its size.
        bytes: u64,
    },
    /// Not UTF-8 text.
    #[error("{path}: not UTF-8 text, expected a text file")]
    NotText {
        /// The path as given.
        path: String,
    },
    /// The OS refused (missing, permission).
    #[error("{path}: {reason}")]
    Io {
        /// The path as given.
        path: String,
        /// The OS error.
        reason: String,
    },
}

fn kind_of(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a named pipe (FIFO)"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_block_device() || t.is_char_device() {
        "a device"
    } else {
        "not a regular file"
    }
}

/// The bytes of the regular file at `path` (symbolic links followed), refusing anything else
/// without blocking on it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, InputFileError> {
    let shown = || path.display().to_string();
    let io = |e: std::io::Error| InputFileError::Io {
        path: shown(),
        reason: e.to_string(),
    };
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
        .open(path)
        .map_err(io)?;
    let m = f.metadata().map_err(io)?;
    if !m.is_file() {
        return Err(InputFileError::NotRegular {
            path: shown(),
            kind: kind_of(m.file_type()),
        });
    }
    if m.len() > MAX_INPUT_BYTES {
        return Err(InputFileError::TooLarge {
            path: shown(),
            bytes: m.len(),
        });
    }
    let mut bytes = Vec::with_capacity(m.len() as usize);
    // One byte past the bound tells a file that grew while it was read.
    (&mut f)
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputFileError::TooLarge {
            path: shown(),
            bytes: bytes.len() as u64,
        });
    }
    Ok(bytes)
}

/// The text of the regular file at `path` ([`read_bytes`], then UTF-8).
pub fn read_text(path: &Path) -> Result<String, InputFileError> {
    String::from_utf8(read_bytes(path)?).map_err(|_| InputFileError::NotText {
        path: path.display().to_string(),
    })
}

/// A TOML parse error of `text` as `line L, column C: message`, without the line itself (the
/// parser's own text quotes it, which for a file that is not ours could be anything).
pub fn toml_error(e: &toml::de::Error, text: &str) -> String {
    let message = e.message().trim();
    match e.span() {
        Some(span) => {
            let at = span.start.min(text.len());
            let before = text.get(..at).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message.to_string(),
    }
}

/// `s` cut to at most `max` characters, with `...` where it was cut (for keys and values quoted
/// in errors).
pub fn truncated(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let head: String = s.chars().take(max).collect();
        format!("{head}...")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_are_read() {
        let dir = std::env::temp_dir().join(format!("ivf-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.toml");
        std::fs::write(&file, "x = 1\n").unwrap();
        assert_eq!(read_text(&file).unwrap(), "x = 1\n");
        let e = read_text(&dir).unwrap_err();
        assert!(
            matches!(
                e,
                InputFileError::NotRegular {
                    kind: "a folder",
                    ..
                }
            ),
            "{e}"
        );
        let fifo = dir.join("pipe");
        let _ = std::fs::remove_file(&fifo);
        rustix::fs::mkfifoat(rustix::fs::CWD, &fifo, rustix::fs::Mode::RWXU).unwrap();
        // Would block forever if the open waited for a writer.
        let e = read_text(&fifo).unwrap_err().to_string();
        assert!(
            e.contains("named pipe") && e.contains("expected a regular file"),
            "{e}"
        );
        let e = read_text(&dir.join("none")).unwrap_err();
        assert!(matches!(e, InputFileError::Io { .. }), "{e}");
        std::fs::write(&file, [0xff, 0xfe, b'\n']).unwrap();
        assert!(matches!(
            read_text(&file),
            Err(InputFileError::NotText { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn toml_errors_name_the_place_not_the_line() {
        let text = "a = 1\nroot:secret:1:2\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let m = toml_error(&e, text);
        assert!(m.starts_with("line 2, column "), "{m}");
        assert!(!m.contains("secret"), "{m}");
        assert_eq!(truncated("abcdef", 3), "abc...");
        assert_eq!(truncated("abc", 3), "abc");
    }
}
