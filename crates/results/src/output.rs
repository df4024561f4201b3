//! The one output policy of every command: nothing is lost.
//!
//! An output is a folder written whole or not at all:
//! - its files are written into a hidden sibling `.NAME.ivf-partial-PID` (with a marker file, so
//!   that a run killed on the way leaves a folder the next run knows to be ours and removes);
//! - at the end a `manifest.json` lists every file with its size and SHA-256 (format
//!   [`FORMAT`]), with the command, commit, machine and time;
//! - the staged folder then takes the place of the output folder in one step (Linux
//!   `renameat2(RENAME_EXCHANGE)`; a plain rename when nothing was there), so a reader, or a
//!   kill at any moment, sees either the old complete set or the new complete set.
//!
//! An output folder that exists and is not empty is refused unless `force`. With `force` it is
//! replaced only when it is an earlier output of the same command, every file in it is listed in
//! its manifest and unchanged since; otherwise it is refused naming the first file that is not
//! ours (or that changed). The replaced set is then deleted file by file as its manifest lists
//! them, never as a whole tree. `/`, the home folder, the working folder and its ancestors, a
//! folder holding `.git`, the folders a command reads (`protect`) and their ancestors, and
//! anything that is not a folder are never replaced. Concurrent runs into one output folder are
//! refused by a lock (`.NAME.ivf-lock` beside it, released by the OS when a run dies).

use crate::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

use crate::manifest::{Details, Head, Manifest};
pub use crate::manifest::{ListedFile, FORMAT, MANIFEST};
/// The marker file of a folder being staged (removed just before it is moved into place).
const STAGING_MARKER: &str = ".ivf-staging";
/// Deepest folder nesting walked inside an output folder.
const MAX_DEPTH: usize = 16;

/// Where a result came from: the command line and the binary's commit.
#[derive(Clone, Debug)]
pub struct Provenance {
    /// The command line (lossy UTF-8).
    pub command: Vec<String>,
    /// The commit the binary was built from.
    pub commit: String,
    /// CPU model and cores.
    pub machine: String,
}

impl Provenance {
    /// This process: its arguments (non-UTF-8 ones shown lossily), [`crate::provenance::COMMIT`]
    /// and this machine.
    pub fn of_this_process() -> Self {
        Provenance {
            command: std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect(),
            commit: crate::provenance::COMMIT.to_string(),
            machine: crate::provenance::machine(),
        }
    }
}

/// How an output folder may be created.
#[derive(Clone, Debug)]
pub struct OutputOptions<'a> {
    /// The command that writes it (`experiment`, `report`, ...): `force` replaces only an
    /// earlier output of the same command.
    pub kind: &'a str,
    /// Replace an earlier output of ours (only the files its manifest lists).
    pub force: bool,
    /// Folders the command reads: never replaced, nor any folder that holds them.
    pub protect: Vec<PathBuf>,
}

impl<'a> OutputOptions<'a> {
    /// Options for command `kind`.
    pub fn new(kind: &'a str, force: bool) -> Self {
        OutputOptions {
            kind,
            force,
            protect: Vec::new(),
        }
    }

    /// Also protect `dir` (an input folder).
    pub fn protecting(mut self, dir: &Path) -> Self {
        self.protect.push(dir.to_path_buf());
        self
    }
}

/// What finishing an output did.
#[derive(Debug, Default)]
pub struct Finished {
    /// Whether an earlier output was replaced.
    pub replaced: bool,
    /// Files of the earlier output that could not be removed, with the reason (left in place).
    pub left: Vec<String>,
}

/// An output folder being written.
pub struct OutputDir {
    target: PathBuf,
    stage: PathBuf,
    kind: String,
    lock: Option<Lock>,
    finished: bool,
}

fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |e| Error::io(action, path, e)
}

/// `path` made absolute and free of `.`/`..` and symbolic links in the part that exists.
fn resolve(path: &Path) -> Result<PathBuf> {
    if path.as_os_str().is_empty() {
        return Err(Error::input("--out is empty, expected a folder"));
    }
    let cwd = std::env::current_dir().map_err(io("read", Path::new(".")))?;
    let abs = cwd.join(path);
    // The longest existing prefix is canonicalised; the rest may hold only plain names.
    let mut existing = abs.clone();
    let mut rest = Vec::new();
    loop {
        if existing.symlink_metadata().is_ok() {
            break;
        }
        match (existing.parent(), existing.file_name()) {
            (Some(p), Some(n)) => {
                rest.push(n.to_owned());
                existing = p.to_path_buf();
            }
            _ => break,
        }
    }
    let mut out = existing
        .canonicalize()
        .map_err(|e| Error::input(format!("--out {}: {e}", path.display())))?;
    for n in rest.iter().rev() {
        let c = Path::new(n);
        if c.components().any(|c| !matches!(c, Component::Normal(_))) {
            return Err(Error::input(format!(
                "--out {}: a folder that does not exist yet may not contain . or ..",
                path.display()
            )));
        }
        out.push(n);
    }
    Ok(out)
}

/// Refuse `path` when it lies below `dir` (lexically) through a symbolic link: an output a
/// command puts inside a folder of its own (a sweep's `merged/`) stays inside it.
pub fn refuse_links_below(dir: &Path, path: &Path) -> Result<()> {
    let Ok(rest) = path.strip_prefix(dir) else {
        return Ok(());
    };
    let mut p = dir.to_path_buf();
    for c in rest.components() {
        p.push(c);
        if p.symlink_metadata()
            .is_ok_and(|m| m.file_type().is_symlink())
        {
            return Err(Error::input(format!(
                "--out {}: {} is a symbolic link; an output inside {} is written only into its own folders",
                path.display(),
                p.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

/// Folders that are never replaced, named in the error.
fn refuse_protected(shown: &Path, abs: &Path, protect: &[PathBuf]) -> Result<()> {
    let refuse = |why: &str| {
        Err(Error::input(format!(
            "--out {}: {why}; an output folder must be a folder of its own",
            shown.display()
        )))
    };
    if abs.parent().is_none() {
        return refuse("is the root folder");
    }
    if let Some(home) = std::env::var_os("HOME").and_then(|h| Path::new(&h).canonicalize().ok()) {
        if abs == home {
            return refuse("is the home folder");
        }
    }
    if let Ok(cwd) = std::env::current_dir().and_then(|c| c.canonicalize()) {
        if cwd.starts_with(abs) {
            return refuse("is the working folder or holds it");
        }
    }
    if abs.join(".git").symlink_metadata().is_ok() {
        return refuse("is a repository (it holds .git)");
    }
    for p in protect {
        if let Ok(p) = p.canonicalize() {
            if p.starts_with(abs) {
                return Err(Error::input(format!(
                    "--out {}: holds {}, which this command reads; choose another output folder",
                    shown.display(),
                    p.display()
                )));
            }
        }
    }
    Ok(())
}

/// An exclusive lock on an output folder, held while it is written.
struct Lock {
    file: Option<File>,
    path: PathBuf,
}

impl Drop for Lock {
    /// The lock file goes while still locked: a run that opened it meanwhile finds, once it holds
    /// the lock, that the path no longer names its file and takes it anew.
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        self.file = None;
    }
}

impl Lock {
    /// Take the lock file beside `target` or refuse: another run is writing it.
    fn take(target: &Path, shown: &Path) -> Result<Self> {
        let path = sibling(target, "lock");
        for _ in 0..8 {
            let file = File::options()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(io("create", &path))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(Error::Busy { what: format!(
                        "--out {}: another ivf run is writing this folder (it holds {}); wait for it or choose another folder",
                        shown.display(),
                        path.display()
                    )})
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(Error::io("lock", &path, e)),
            }
            // The lock file may have been removed and made anew between open and lock: the
            // lock counts only on the file that is at the path now.
            use std::os::unix::fs::MetadataExt;
            let held = file.metadata().map_err(io("read", &path))?;
            match path.metadata() {
                Ok(now) if now.ino() == held.ino() && now.dev() == held.dev() => {
                    return Ok(Lock {
                        file: Some(file),
                        path,
                    })
                }
                _ => continue,
            }
        }
        Err(Error::input(format!(
            "--out {}: its lock file {} keeps changing; another ivf run is writing this folder",
            shown.display(),
            path.display()
        )))
    }
}

/// The hidden sibling `.NAME.ivf-WHAT` of `target`.
fn sibling(target: &Path, what: &str) -> PathBuf {
    let name = target
        .file_name()
        .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
    target.with_file_name(format!(".{name}.ivf-{what}"))
}

/// SHA-256 and size of a regular file (anything else is refused without being opened).
pub fn digest(path: &Path) -> Result<(u64, String)> {
    let m = path.symlink_metadata().map_err(io("read", path))?;
    if !m.is_file() {
        return Err(Error::input(format!(
            "{}: not a regular file",
            path.display()
        )));
    }
    let mut f = File::open(path).map_err(io("read", path))?;
    let mut h = Sha256::new();
    let bytes = std::io::copy(&mut f, &mut h).map_err(io("read", path))?;
    Ok((bytes, hex(&h.finalize())))
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of `bytes`, in hex, as manifests list it.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Every entry under `dir`: `(relative path, is a regular file)`; folders after their contents.
fn walk(dir: &Path) -> Result<Vec<(String, PathBuf, std::fs::FileType)>> {
    let mut out = Vec::new();
    let mut stack = vec![(dir.to_path_buf(), String::new(), 0usize)];
    let mut folders = Vec::new();
    while let Some((d, rel, depth)) = stack.pop() {
        if depth > MAX_DEPTH {
            return Err(Error::input(format!(
                "{}: nested deeper than {MAX_DEPTH} folders, not an output of ours",
                d.display()
            )));
        }
        let mut entries: Vec<_> = std::fs::read_dir(&d)
            .map_err(io("read", &d))?
            .collect::<std::io::Result<_>>()
            .map_err(io("read", &d))?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let name = e.file_name().to_string_lossy().into_owned();
            let r = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let t = e.file_type().map_err(io("read", &e.path()))?;
            if t.is_dir() {
                stack.push((e.path(), r.clone(), depth + 1));
                folders.push((r, e.path(), t));
            } else {
                out.push((r, e.path(), t));
            }
        }
    }
    folders.reverse();
    out.extend(folders);
    Ok(out)
}

/// The manifest of an output folder as JSON, if it is a regular file of our format (a FIFO, a
/// symbolic link or a folder in its place is not opened).
pub fn read_manifest_value(dir: &Path) -> Option<serde_json::Value> {
    let p = dir.join(MANIFEST);
    if !p.symlink_metadata().ok()?.is_file() {
        return None;
    }
    let bytes = ivf_kinematics::input_file::read_bytes(&p).ok()?;
    let v: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
    (v.get("format")?.as_str()? == FORMAT).then_some(v)
}

/// The manifest of an output folder, if it is one of ours: `(kind, files)`.
pub fn read_manifest(dir: &Path) -> Option<(String, Vec<ListedFile>)> {
    kind_and_listing(&read_manifest_value(dir)?)
}

/// The kind and the listing of a manifest read by [`read_manifest_value`].
pub fn kind_and_listing(v: &serde_json::Value) -> Option<(String, Vec<ListedFile>)> {
    let kind = v.get("kind")?.as_str()?.to_string();
    let files = serde_json::from_value(v.get("listing")?.clone()).ok()?;
    Some((kind, files))
}

/// Check that every file in `dir` is listed in its manifest and unchanged: the condition for
/// replacing it. The error names the first file that is not ours.
fn verify_ours(dir: &Path, shown: &Path, kind: &str) -> Result<Vec<ListedFile>> {
    let Some((found, listed)) = read_manifest(dir) else {
        return Err(Error::input(format!(
            "--out {}: not an output of ivf (no {MANIFEST} of format {FORMAT}); refused even with --force, as its files are not ours to delete",
            shown.display()
        )));
    };
    if found != kind {
        return Err(Error::input(format!(
            "--out {}: holds the output of `ivf {found}`, not of `ivf {kind}`; choose another folder",
            shown.display()
        )));
    }
    for (rel, path, t) in walk(dir)? {
        if t.is_dir() || rel == MANIFEST {
            continue;
        }
        let Some(l) = listed.iter().find(|l| l.path == rel) else {
            return Err(Error::input(format!(
                "--out {}: {rel} was not written by ivf (not in its {MANIFEST}); refused even with --force: move it away first",
                shown.display()
            )));
        };
        if !t.is_file() {
            return Err(Error::input(format!(
                "--out {}: {rel} is not a regular file; refused even with --force",
                shown.display()
            )));
        }
        let (bytes, sha) = digest(&path)?;
        if bytes != l.bytes || sha != l.sha256 {
            return Err(Error::input(format!(
                "--out {}: {rel} changed since ivf wrote it ({bytes} bytes, was {}); refused even with --force: move it away first",
                shown.display(),
                l.bytes
            )));
        }
    }
    Ok(listed)
}

/// Delete an output folder of ours: the files its manifest lists (if unchanged), the manifest,
/// then the folders left empty. Anything else stays; it is returned as "left".
fn remove_listed(dir: &Path) -> Vec<String> {
    let mut left = Vec::new();
    let listed = read_manifest(dir).map(|(_, l)| l).unwrap_or_default();
    for l in &listed {
        let p = dir.join(&l.path);
        match digest(&p) {
            Ok((b, s)) if b == l.bytes && s == l.sha256 => {
                if let Err(e) = std::fs::remove_file(&p) {
                    left.push(format!("{}: {e}", p.display()));
                }
            }
            Ok(_) => left.push(format!("{}: changed since ivf wrote it", p.display())),
            Err(_) => {}
        }
    }
    let _ = std::fs::remove_file(dir.join(STAGING_MARKER));
    if let Ok(entries) = walk(dir) {
        // Files first, then folders deepest first (walk's order).
        for (rel, p, t) in entries {
            if t.is_dir() {
                let _ = std::fs::remove_dir(&p);
            } else if rel != MANIFEST {
                left.push(format!(
                    "{}: not listed in its manifest",
                    dir.join(rel).display()
                ));
            }
        }
    }
    // The manifest last: a run killed before this point leaves a folder that the next run
    // still recognises as ours (after it, the folder is empty and goes as such).
    let _ = std::fs::remove_file(dir.join(MANIFEST));
    if std::fs::remove_dir(dir).is_err() && left.is_empty() {
        left.push(format!("{}: not empty", dir.display()));
    }
    left
}

/// Remove a staged folder of a dead run, its marker last: a run killed on the way leaves a
/// folder the next run still knows to be ours.
fn remove_staged(p: &Path) -> std::io::Result<()> {
    remove_staged_until(p, None)
}

/// [`remove_staged`], stopped after `stop` removals as if the process were killed there (the
/// tests).
#[doc(hidden)]
pub fn remove_staged_until(p: &Path, stop: Option<usize>) -> std::io::Result<()> {
    let entries = walk(p).map_err(|e| std::io::Error::other(e.to_string()))?;
    // Files first, then folders deepest first (walk's order).
    for (k, (_, path, t)) in entries
        .iter()
        .filter(|(rel, _, _)| rel != STAGING_MARKER)
        .enumerate()
    {
        if stop == Some(k) {
            return Ok(());
        }
        if t.is_dir() {
            std::fs::remove_dir(path)?;
        } else {
            std::fs::remove_file(path)?;
        }
    }
    match std::fs::remove_file(p.join(STAGING_MARKER)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    std::fs::remove_dir(p)
}

/// Remove what dead runs left beside `target`: staged folders (ours by their marker or their
/// manifest) and replaced sets not yet deleted. Called with the lock held, so no live run owns
/// them.
fn clean_stale(target: &Path) -> Vec<String> {
    let Some(parent) = target.parent() else {
        return Vec::new();
    };
    let Some(name) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Vec::new();
    };
    let prefix = format!(".{name}.ivf-partial-");
    let aside = format!(".{name}.ivf-old-");
    let mut left = Vec::new();
    let Ok(entries) = std::fs::read_dir(parent) else {
        return left;
    };
    for e in entries.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if let Some(pid) = n.strip_prefix(&aside) {
            // An old set moved aside by a run that died before its new set was in place.
            if !pid.is_empty()
                && pid.bytes().all(|b| b.is_ascii_digit())
                && read_manifest(&e.path()).is_some()
            {
                if target.symlink_metadata().is_err() {
                    let _ = std::fs::rename(e.path(), target);
                } else {
                    left.extend(remove_listed(&e.path()));
                }
            }
            continue;
        }
        let Some(pid) = n.strip_prefix(&prefix) else {
            continue;
        };
        if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        let p = e.path();
        if !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        if p.join(STAGING_MARKER).is_file() {
            // A folder being staged: everything in it was written by the dead run.
            if let Err(err) = remove_staged(&p) {
                left.push(format!("{}: {err}", p.display()));
            }
        } else if read_manifest(&p).is_some() {
            left.extend(remove_listed(&p));
        } else if std::fs::remove_dir(&p).is_err() {
            left.push(format!("{}: not recognised as ours, left", p.display()));
        }
    }
    left
}

/// Steps of [`OutputDir::finish`], for the tests that stop a run between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[doc(hidden)]
pub enum FinishStep {
    /// The manifest is written into the staged folder.
    Manifest,
    /// The staging marker is removed.
    Unmarked,
    /// The staged folder is in place (the old set, if any, where the staged folder was).
    Swapped,
    /// The old set is deleted.
    Cleaned,
}

impl OutputDir {
    /// Start writing the output folder `target` under the policy of this module.
    pub fn create(target: &Path, options: &OutputOptions) -> Result<Self> {
        let abs = resolve(target)?;
        refuse_protected(target, &abs, &options.protect)?;
        if let Ok(m) = abs.symlink_metadata() {
            let m = if m.file_type().is_symlink() {
                abs.metadata().map_err(io("read", &abs))?
            } else {
                m
            };
            if !m.is_dir() {
                return Err(Error::input(format!(
                    "--out {}: exists and is not a folder; expected a folder (it is not replaced)",
                    target.display()
                )));
            }
        }
        let parent = abs.parent().expect("not the root: refused above");
        std::fs::create_dir_all(parent).map_err(io("create", parent))?;
        let lock = Lock::take(&abs, target)?;
        // Stale leftovers of dead runs go first; their reasons are reported only if a problem
        // stops this run.
        let _ = clean_stale(&abs);
        let non_empty = std::fs::read_dir(&abs).is_ok_and(|mut d| d.next().is_some());
        if non_empty {
            if !options.force {
                return Err(Error::input(format!(
                    "--out {}: folder is not empty; pass --force to replace an earlier output of `ivf {}` (only the files its {MANIFEST} lists are deleted), or choose another folder",
                    target.display(),
                    options.kind
                )));
            }
            verify_ours(&abs, target, options.kind)?;
        }
        let stage = sibling(&abs, &format!("partial-{}", std::process::id()));
        std::fs::create_dir(&stage).map_err(io("create", &stage))?;
        let dir = OutputDir {
            target: abs,
            stage,
            kind: options.kind.to_string(),
            lock: Some(lock),
            finished: false,
        };
        File::create(dir.stage.join(STAGING_MARKER))
            .map_err(io("create", &dir.stage.join(STAGING_MARKER)))?;
        Ok(dir)
    }

    /// Path of a file (or sub-folder) inside the folder being written.
    pub fn path(&self, name: &str) -> PathBuf {
        self.stage.join(name)
    }

    /// Make a sub-folder.
    pub fn create_dir(&self, name: &str) -> Result<PathBuf> {
        let p = self.path(name);
        std::fs::create_dir_all(&p).map_err(io("create", &p))?;
        Ok(p)
    }

    /// Write a file.
    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> Result<()> {
        let p = self.path(name);
        std::fs::write(&p, bytes).map_err(io("write", &p))
    }

    /// Write a file with `f` given its path.
    pub fn write_with(&self, name: &str, f: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        f(&self.path(name))
    }

    /// Write the manifest (the head, `details` of this kind of output, the listing) and put
    /// the folder in place of the target, whole.
    pub fn finish<D: Details>(self, provenance: &Provenance, details: &D) -> Result<Finished> {
        self.finish_until(provenance, details, None)
    }

    /// [`Self::finish`] with the provenance of this process.
    pub fn finish_with<D: Details>(self, details: &D) -> Result<Finished> {
        self.finish(&Provenance::of_this_process(), details)
    }

    /// [`Self::finish`], stopped after `stop` as if the process were killed there (the tests).
    #[doc(hidden)]
    pub fn finish_until<D: Details>(
        mut self,
        provenance: &Provenance,
        details: &D,
        stop: Option<FinishStep>,
    ) -> Result<Finished> {
        let die = |s: &mut Self, at: FinishStep| {
            if stop == Some(at) {
                // A killed process runs no destructor: the lock goes (the OS drops it), the
                // staged folder stays.
                s.lock = None;
                s.finished = true;
                true
            } else {
                false
            }
        };
        let mut listing = Vec::new();
        for (rel, path, t) in walk(&self.stage)? {
            if t.is_dir() || rel == STAGING_MARKER {
                continue;
            }
            let (bytes, sha256) = digest(&path)?;
            listing.push(ListedFile {
                path: rel,
                bytes,
                sha256,
            });
        }
        let manifest = Manifest {
            head: Head {
                format: FORMAT.into(),
                kind: self.kind.clone(),
                schema: D::SCHEMA.into(),
                command: provenance.command.clone(),
                version: env!("CARGO_PKG_VERSION").into(),
                commit: provenance.commit.clone(),
                machine: provenance.machine.clone(),
                unix_time_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs()),
            },
            details,
            listing,
        };
        let mpath = self.stage.join(MANIFEST);
        let mut f = File::create(&mpath).map_err(io("write", &mpath))?;
        f.write_all(manifest.to_json().as_bytes())
            .and_then(|()| f.sync_all())
            .map_err(io("write", &mpath))?;
        if die(&mut self, FinishStep::Manifest) {
            return Ok(Finished::default());
        }
        let marker = self.stage.join(STAGING_MARKER);
        std::fs::remove_file(&marker).map_err(io("remove", &marker))?;
        if die(&mut self, FinishStep::Unmarked) {
            return Ok(Finished::default());
        }
        let replaced = self.target.exists();
        if replaced {
            match rustix::fs::renameat_with(
                rustix::fs::CWD,
                &self.stage,
                rustix::fs::CWD,
                &self.target,
                rustix::fs::RenameFlags::EXCHANGE,
            ) {
                Ok(()) => {}
                // File systems without the exchange (NFS): the old set is moved aside first
                // and the next run puts it back if this one dies before the new set is in.
                Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {
                    let aside = sibling(&self.target, &format!("old-{}", std::process::id()));
                    std::fs::rename(&self.target, &aside).map_err(io("move", &self.target))?;
                    std::fs::rename(&self.stage, &self.target).map_err(io("move", &self.target))?;
                    std::fs::rename(&aside, &self.stage).map_err(io("move", &aside))?;
                }
                Err(e) => return Err(Error::io("move", &self.target, e.into())),
            }
        } else {
            std::fs::rename(&self.stage, &self.target).map_err(io("move", &self.target))?;
        }
        self.finished = true;
        if die(&mut self, FinishStep::Swapped) {
            return Ok(Finished::default());
        }
        // The old set now sits where the staged folder was; it was checked to be ours.
        let left = if replaced {
            if read_manifest(&self.stage).is_some() {
                remove_listed(&self.stage)
            } else {
                // An empty folder was replaced.
                let _ = std::fs::remove_dir(&self.stage);
                Vec::new()
            }
        } else {
            Vec::new()
        };
        let _ = die(&mut self, FinishStep::Cleaned);
        Ok(Finished { replaced, left })
    }

    /// The output folder (absolute).
    pub fn target(&self) -> &Path {
        &self.target
    }
}

impl Drop for OutputDir {
    /// An unfinished folder (an error or a panic on the way) leaves nothing behind.
    fn drop(&mut self) {
        if !self.finished {
            let _ = remove_staged(&self.stage);
        }
    }
}

/// The error of a CSV write to `path`: the machine's (I/O) apart from the data's.
pub fn csv_error(path: &Path) -> impl Fn(csv::Error) -> Error + '_ {
    move |e| match e.into_kind() {
        csv::ErrorKind::Io(e) => Error::io("write", path, e),
        other => Error::input(format!("cannot write {}: {other:?}", path.display())),
    }
}

/// Write rows as CSV with a header from their serde field names.
pub fn write_csv<T: serde::Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = T>,
) -> Result<()> {
    let err = csv_error(path);
    let mut w = csv::Writer::from_path(path).map_err(&err)?;
    for r in rows {
        w.serialize(r).map_err(&err)?;
    }
    w.flush().map_err(io("write", path))
}

#[cfg(test)]
mod tests;
