//! The layout of a results folder: each experiment in a folder of its own name beside the other
//! commands' folders.

use crate::Error;

/// Folder names the results folder holds besides experiments.
const RESERVED: [&str; 4] = ["figures", "latency", "bench_problems", "qpbenchmark"];

/// An experiment name is its folder's name in the results folder: a plain name (letters,
/// digits, `-`, `_`, `.`; not starting with `.`), not one of the other commands' folders.
pub fn check_name(name: &str) -> Result<(), Error> {
    let plain = !name.is_empty()
        && name.len() <= 100
        && !name.starts_with('.')
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b));
    if !plain {
        return Err(Error::input(format!(
            "experiment name {name:?}: expected a plain name of at most 100 letters, digits, '-', '_' or '.', not starting with '.' (it names the experiment's folder)"
        )));
    }
    if RESERVED.contains(&name) {
        return Err(Error::input(format!(
            "experiment name {name:?}: the results folder keeps {name}/ for another command; choose another name"
        )));
    }
    Ok(())
}
