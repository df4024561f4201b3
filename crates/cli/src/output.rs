//! Output folders that are written whole or not at all: files go into a hidden temporary
//! sibling folder, which replaces the output folder only when every file is written (with a
//! `manifest.json`: command, commit, machine, time). A non-empty output folder is refused unless
//! the user passes `--force`, so a rerun never mixes with an old one.

use crate::input::InputError;
use crate::provenance::{machine, COMMIT};
use std::path::{Path, PathBuf};

/// An output folder being written.
pub struct OutputDir {
    target: PathBuf,
    tmp: PathBuf,
    finished: bool,
}

fn io_err(what: &str, path: &Path, e: std::io::Error) -> InputError {
    InputError(format!("cannot {what} {}: {e}", path.display()))
}

impl OutputDir {
    /// Start writing `target`; refused when it exists non-empty and `force` is not set.
    pub fn create(target: &Path, force: bool) -> Result<Self, InputError> {
        if target.is_file() {
            return Err(InputError(format!(
                "--out {}: is a file, expected a folder",
                target.display()
            )));
        }
        let non_empty = std::fs::read_dir(target).is_ok_and(|mut d| d.next().is_some());
        if non_empty && !force {
            return Err(InputError(format!(
                "--out {}: folder is not empty; pass --force to replace it, or choose another folder",
                target.display()
            )));
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_else(|| "out".into());
        let parent = target.parent().filter(|p| !p.as_os_str().is_empty());
        let tmp = parent
            .unwrap_or(Path::new("."))
            .join(format!(".{name}.partial-{}", std::process::id()));
        if let Some(p) = parent {
            std::fs::create_dir_all(p).map_err(|e| io_err("create", p, e))?;
        }
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).map_err(|e| io_err("create", &tmp, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            finished: false,
        })
    }

    /// Path of a file (or sub-folder) inside the folder being written.
    pub fn path(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Write a text file.
    pub fn write(&self, name: &str, text: &str) -> Result<(), InputError> {
        let p = self.path(name);
        std::fs::write(&p, text).map_err(|e| io_err("write", &p, e))
    }

    /// Write a file with `f` given its path.
    pub fn write_with(
        &self,
        name: &str,
        f: impl FnOnce(&Path) -> Result<(), InputError>,
    ) -> Result<(), InputError> {
        f(&self.path(name))
    }

    /// Write the manifest (with `extra` fields: seed, counts, options) and put the folder in
    /// place of the target.
    pub fn finish_with(mut self, extra: serde_json::Value) -> Result<(), InputError> {
        let mut manifest = serde_json::json!({
            "command": std::env::args().collect::<Vec<_>>(),
            "version": env!("CARGO_PKG_VERSION"),
            "commit": COMMIT,
            "machine": machine(),
            "unix_time_s": std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        });
        if let (Some(m), Some(e)) = (manifest.as_object_mut(), extra.as_object()) {
            m.extend(e.clone());
        }
        self.write("manifest.json", &format!("{manifest:#}\n"))?;
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target)
                .map_err(|e| io_err("replace", &self.target, e))?;
        }
        std::fs::rename(&self.tmp, &self.target).map_err(|e| io_err("create", &self.target, e))?;
        self.finished = true;
        Ok(())
    }
}

impl Drop for OutputDir {
    /// An unfinished folder (an error or a panic on the way) leaves nothing behind.
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Write rows as CSV with a header from their serde field names.
pub fn write_csv<T: serde::Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = T>,
) -> Result<(), InputError> {
    let err = |e: csv::Error| InputError(format!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    for r in rows {
        w.serialize(r).map_err(err)?;
    }
    w.flush().map_err(|e| io_err("write", path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ivf-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_finished_folder_replaces_the_old_one_whole() {
        let d = scratch("replace");
        let out = d.join("res");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("old.csv"), "stale").unwrap();
        // Not empty: refused without --force, and the old file is untouched.
        let e = OutputDir::create(&out, false).err().unwrap();
        assert!(e.0.contains("not empty") && e.0.contains("--force"), "{e}");
        let o = OutputDir::create(&out, true).unwrap();
        o.write("new.csv", "a,b\n").unwrap();
        assert!(
            out.join("old.csv").exists(),
            "nothing replaced before finish"
        );
        o.finish_with(serde_json::json!({"seed": 7})).unwrap();
        assert!(!out.join("old.csv").exists() && out.join("new.csv").exists());
        let m = std::fs::read_to_string(out.join("manifest.json")).unwrap();
        assert!(
            m.contains("commit") && m.contains("command") && m.contains("\"seed\": 7"),
            "{m}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_unfinished_folder_leaves_nothing() {
        let d = scratch("abort");
        let out = d.join("res");
        {
            let o = OutputDir::create(&out, false).unwrap();
            o.write("half.csv", "a\n").unwrap();
        } // dropped: an error happened before finish
        assert!(!out.exists());
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            0,
            "no partial folder left"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}
