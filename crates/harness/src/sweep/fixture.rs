//! Test fixtures of the sweep modules: a small sweep planned in a temporary folder.

use super::plan::Plan;
use super::spec::Sweep;
use std::path::PathBuf;

/// Two cells of a short exp2 (one subject, one trial, 2 s): `beta.k` at 0 and 0.2.
pub const SMALL: &str = "base = \"exp2\"
seeds = [1]
[set]
subjects = 1
trials = 1
timeout_s = 2.0
[factors]
beta.k = [0.0, 0.2]
";

/// A sweep planned into `dir` inside a temporary folder (removed when this is dropped).
pub struct Planned {
    /// The temporary folder.
    pub tmp: tempfile::TempDir,
    /// The sweep folder.
    pub dir: PathBuf,
    /// Its plan, as loaded back.
    pub plan: Plan,
}

/// `text` planned into a fresh sweep folder.
pub fn planned(text: &str) -> Planned {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("small.toml");
    std::fs::write(&file, text).unwrap();
    let (sweep, text) = Sweep::load(&file).unwrap();
    let cells = sweep.cells(false).unwrap();
    let dir = tmp.path().join("sweep");
    assert!(Plan::new(&sweep, &text, "small.toml", cells)
        .write(&dir)
        .unwrap());
    let plan = Plan::load(&dir).unwrap();
    Planned { tmp, dir, plan }
}
