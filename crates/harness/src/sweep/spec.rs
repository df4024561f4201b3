//! The sweep file: a base experiment, seeds, fixed overrides and factors by dotted key, and its
//! expansion into cells (one experiment run each).
//!
//! ```toml
//! base = "exp2"                 # a built-in experiment, or a file relative to this one
//! seeds = [1, 2, 3]
//! [set]                         # fixed overrides
//! subjects = 2
//! [factors]                     # the grid: the product of these lists, first key slowest
//! "operator.contact_patience_s.mean" = [1.0, 5.0, 30.0]
//! "beta.k" = [0.0, 0.2]
//! ```
//!
//! Keys may be quoted (`"beta.k"`) or written as TOML dotted keys or sub-tables; every key must
//! name a value of the experiment schema, with that value's type, and every cell must pass the
//! experiment's own checks. Cells are ordered by the factors (first slowest), seeds innermost.

use ivf_results::{Error, Result};
use ivf_sim::Experiment;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Most cells of a sweep without `--allow-large`.
pub const LARGE_GRID: u64 = 1_000_000;
/// Most cells of a sweep even with `--allow-large`.
pub const MAX_GRID: u64 = 1_000_000_000;
/// Most parts of a dotted key (`operator.contact_patience_s.mean` has 3).
pub const MAX_KEY_PARTS: usize = 16;
/// Longest dotted key (characters).
pub const MAX_KEY_LEN: usize = 256;

/// A sweep file, parsed.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepFile {
    #[serde(default)]
    pub(super) base: Option<String>,
    #[serde(default)]
    pub(super) bench: Option<Table>,
    pub(super) seeds: Vec<u64>,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default)]
    pub(super) set: Table,
    #[serde(default)]
    pub(super) factors: Table,
}

/// What a cell runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// An experiment (`base = ...`): deterministic rows.
    Experiment,
    /// A solver timing run over exported problems (`[bench]`): rows with wall times, comparable
    /// only on one CPU model.
    BenchProblems,
}

impl CellKind {
    /// Its name in `plan.json`.
    pub fn name(self) -> &'static str {
        match self {
            CellKind::Experiment => "experiment",
            CellKind::BenchProblems => "bench-problems",
        }
    }
    /// The kind named `s` in `plan.json`.
    pub fn parse(s: &str) -> Option<Self> {
        [CellKind::Experiment, CellKind::BenchProblems]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

/// A timing cell's configuration (`[bench]` of a sweep file, with its defaults): the problem
/// folders (relative to the sweep file), solvers, accuracy levels, solves per problem and mode,
/// and whether to leave out warm starts. `seed` numbers the repetition (nothing is drawn).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchSpec {
    /// Folders of exported problems.
    pub problems: Vec<String>,
    /// Solvers (`goldfarb-idnani`, `clarabel`, `osqp`).
    #[serde(default = "default_solvers")]
    pub solvers: Vec<String>,
    /// Accuracy levels (`default`, `high_accuracy`, `low_accuracy`).
    #[serde(default = "default_settings")]
    pub settings: Vec<String>,
    /// Solves per problem and mode.
    #[serde(default = "default_repeat")]
    pub repeat: u64,
    /// Leave out the warm-start rows.
    #[serde(default)]
    pub cold_only: bool,
    /// The repetition (the sweep's seed).
    #[serde(default)]
    pub seed: u64,
}

fn default_solvers() -> Vec<String> {
    vec!["goldfarb-idnani".into()]
}
fn default_settings() -> Vec<String> {
    vec!["default".into()]
}
fn default_repeat() -> u64 {
    100
}

impl BenchSpec {
    /// Check a resolved timing cell: solvers and levels by name, repeat in range, problem folders
    /// present (relative ones from `dir`).
    pub fn check(&self, dir: Option<&Path>) -> Result<()> {
        use crate::bench_problems::{SettingsLevel, MAX_REPEAT};
        use ivf_qp::SolverKind;
        if self.problems.is_empty() || self.solvers.is_empty() || self.settings.is_empty() {
            return Err(input(
                "bench: problems, solvers and settings must each list at least one".into(),
            ));
        }
        for s in &self.solvers {
            s.parse::<SolverKind>()
                .map_err(|e| Error::input(e.to_string()))
                .map_err(|e| e.context("bench.solvers"))?;
        }
        for s in &self.settings {
            SettingsLevel::parse(s).map_err(|e| e.context("bench.settings"))?;
        }
        ivf_results::error::check_count("repeat", self.repeat, 1, MAX_REPEAT)
            .map_err(|e| e.context("bench"))?;
        for p in self.folders(dir) {
            if !p.is_dir() {
                return Err(input(format!(
                    "bench.problems: {} is not a folder; expected a folder of exported problems (ivf export-problems)",
                    p.display()
                )));
            }
            crate::bench_problems::problem_files(&p).map_err(|e| e.context("bench.problems"))?;
        }
        Ok(())
    }

    /// The problem folders, relative ones taken from `dir`.
    pub fn folders(&self, dir: Option<&Path>) -> Vec<PathBuf> {
        self.problems
            .iter()
            .map(|p| match dir {
                Some(d) if Path::new(p).is_relative() => d.join(p),
                _ => PathBuf::from(p),
            })
            .collect()
    }
}

/// A sweep: the base experiment with the fixed overrides applied, the factors and the seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// What its cells run.
    pub kind: CellKind,
    /// What it asks.
    pub description: String,
    /// The base as the file names it.
    pub base: String,
    /// The folder relative paths of the base experiment are taken from (None: built-in).
    pub source_dir: Option<PathBuf>,
    /// The base experiment with `[set]` applied, as a complete TOML table.
    pub resolved_base: Table,
    /// Factors: dotted key and levels, in file order.
    pub factors: Vec<(String, Vec<Value>)>,
    /// Seeds.
    pub seeds: Vec<u64>,
}

/// One cell: an experiment run at one factor level combination and seed.
#[derive(Clone, Debug)]
pub struct Cell {
    /// Stable id: the first 16 hex digits of the SHA-256 of the resolved experiment text.
    pub id: super::CellId,
    /// The seed.
    pub seed: u64,
    /// One level per factor, in factor order.
    pub levels: Vec<Value>,
    /// Each level's place in its factor's list.
    pub index: Vec<usize>,
    /// The resolved experiment (TOML text, seed included).
    pub experiment: String,
}

fn input(what: String) -> Error {
    Error::input(what)
}

/// A value as it stands in tables and errors: strings bare, everything else as TOML.
pub fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "a list",
        Value::Table(_) => "a table",
    }
}

/// `[set]` or `[factors]` as dotted keys: nested tables are walked down to their leaves
/// (`[factors]` leaves are the level lists). Nesting deeper than [`MAX_KEY_PARTS`] is refused
/// here, before it is walked.
pub(super) fn flatten(
    prefix: &str,
    depth: usize,
    t: &Table,
    out: &mut Vec<(String, Value)>,
) -> Result<()> {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if depth >= MAX_KEY_PARTS || key.chars().count() > MAX_KEY_LEN {
            return Err(input(format!(
                "{:?}: expected a dotted key of at most {MAX_KEY_PARTS} parts and {MAX_KEY_LEN} characters",
                ivf_kinematics::input_file::truncated(&key, 60)
            )));
        }
        match v {
            Value::Table(sub) => flatten(&key, depth + 1, sub, out)?,
            v => out.push((key, v.clone())),
        }
    }
    Ok(())
}

/// Top-level keys of the experiment schema that are optional, so absent from a base that leaves
/// them unset: the arm and the back-end.
const OPTIONAL: [&str; 2] = ["robot", "backend"];

/// Set the dotted `key` of the complete experiment table `root` to `value`, with the type the
/// schema has there (an integer is accepted for a number). `what` names the key's place in the
/// sweep file for errors. Returns the value as set.
pub fn set_key(root: &mut Table, key: &str, value: &Value, what: &str) -> Result<Value> {
    if key.chars().count() > MAX_KEY_LEN || key.split('.').count() > MAX_KEY_PARTS {
        return Err(input(format!(
            "{what} {:?}: {} characters in {} parts; expected a dotted key of at most {MAX_KEY_PARTS} parts and {MAX_KEY_LEN} characters",
            ivf_kinematics::input_file::truncated(key, 60),
            key.chars().count(),
            key.split('.').count()
        )));
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(input(format!(
            "{what} {key:?}: expected a dotted key of the experiment file, like \"operator.gentle_force.mean\""
        )));
    }
    if parts[0] == "seed" {
        return Err(input(format!(
            "{what} seed: the seed of every cell comes from the sweep's `seeds` list; list the seeds there"
        )));
    }
    if parts[0] == "name" {
        return Err(input(format!(
            "{what} name: a cell's experiment keeps the base's name"
        )));
    }
    let mut table = root;
    for (i, p) in parts.iter().enumerate() {
        let here = parts[..=i].join(".");
        let last = i + 1 == parts.len();
        if !table.contains_key(*p) {
            if !OPTIONAL.contains(&parts[0]) {
                let mut keys: Vec<&str> = table.keys().map(String::as_str).collect();
                keys.sort_unstable();
                return Err(input(format!(
                    "{what} {key}: the experiment has no key {here}; expected one of {} at that level",
                    keys.join(", ")
                )));
            }
            // A key the base left unset (an optional one is not written): given as it is, and
            // checked when the cell's experiment is parsed.
            if last {
                table.insert((*p).into(), value.clone());
                return Ok(value.clone());
            }
            table.insert((*p).into(), Value::Table(Table::new()));
        }
        let slot = table.get_mut(*p).expect("checked");
        if last {
            let new = match (&*slot, value) {
                (Value::Float(_), Value::Integer(n)) => Value::Float(*n as f64),
                // One name where the schema has a list of them: the list of that one.
                (Value::Array(_), Value::String(_)) => Value::Array(vec![value.clone()]),
                (old, new) if std::mem::discriminant(old) == std::mem::discriminant(new) => {
                    new.clone()
                }
                (old, new) => {
                    return Err(input(format!(
                        "{what} {key} = {}: expected {} (as in the experiment), found {}",
                        show(new),
                        type_name(old),
                        type_name(new)
                    )))
                }
            };
            *slot = new.clone();
            return Ok(new);
        }
        match slot {
            Value::Table(t) => table = t,
            other => {
                return Err(input(format!(
                    "{what} {key}: {here} is {} in the experiment, not a table",
                    type_name(other)
                )))
            }
        }
    }
    unreachable!("the loop returns at the last part")
}

/// The factors of a sweep file (`[factors]`) as dotted keys with their levels typed as the
/// resolved base has them (an integer level of a number becomes the number); `set` is the
/// `[set]` keys, which a factor may not repeat. The ranges are checked when cells resolve.
pub(super) fn typed_factors(
    name: &str,
    table: &Table,
    resolved: &Table,
    set: &[(String, Value)],
) -> Result<Vec<(String, Vec<Value>)>> {
    let mut flat = Vec::new();
    flatten("", 0, table, &mut flat).map_err(|e| e.context(format!("sweep {name}: factors")))?;
    let mut factors = Vec::new();
    for (k, v) in flat {
        let Value::Array(levels) = v else {
            return Err(input(format!(
                "sweep {name}: factors {k} = {}: expected a list of levels",
                show(&v)
            )));
        };
        if levels.is_empty() {
            return Err(input(format!(
                "sweep {name}: factors {k} = []: expected at least one level"
            )));
        }
        // The type now (an integer level of a number becomes the number); the ranges when
        // the cells are resolved.
        let mut typed: Vec<Value> = Vec::with_capacity(levels.len());
        for l in &levels {
            let l = set_key(
                &mut resolved.clone(),
                &k,
                l,
                &format!("sweep {name}: factors"),
            )?;
            if typed.contains(&l) {
                return Err(input(format!(
                    "sweep {name}: factors {k} lists {} twice; expected each level once",
                    show(&l)
                )));
            }
            typed.push(l);
        }
        let levels = typed;
        if set.iter().any(|(s, _)| *s == k) {
            return Err(input(format!(
                "sweep {name}: {k} is both in [set] and in [factors]; expected it in one"
            )));
        }
        factors.push((k, levels));
    }
    Ok(factors)
}

/// The text of a table as the experiment file it stands for.
fn text_of(t: &Table) -> String {
    toml::to_string(t).expect("a TOML table serialises")
}

impl Sweep {
    /// Read a sweep file.
    pub fn load(path: &Path) -> Result<(Self, String)> {
        let text = ivf_kinematics::input_file::read_text(path)
            .map_err(|e| input(format!("sweep file {e}")))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok((Self::parse(&text, &path.display().to_string(), &dir)?, text))
    }

    /// Parse sweep text; `name` names it in errors, `dir` is where a relative base is found.
    pub fn parse(text: &str, name: &str, dir: &Path) -> Result<Self> {
        let file: SweepFile = toml::from_str(text).map_err(|e| {
            input(format!(
                "sweep {name}: {}",
                ivf_kinematics::input_file::toml_error(&e, text)
            ))
        })?;
        if file.seeds.is_empty() {
            return Err(input(format!(
                "sweep {name}: seeds = []: expected at least one seed"
            )));
        }
        for (i, s) in file.seeds.iter().enumerate() {
            if file.seeds[..i].contains(s) {
                return Err(input(format!(
                    "sweep {name}: seeds lists {s} twice; expected each seed once"
                )));
            }
        }
        let (kind, base_name, source_dir, resolved) = match (&file.base, &file.bench) {
            (Some(base), None) => {
                let (dir, resolved) = Self::experiment_base(base, name, dir)?;
                (CellKind::Experiment, base.clone(), dir, resolved)
            }
            (None, Some(bench)) => {
                let spec: BenchSpec = toml::Value::Table(bench.clone())
                    .try_into()
                    .map_err(|e| input(format!("sweep {name}: bench: {e}")))?;
                let d = std::fs::canonicalize(if dir.as_os_str().is_empty() { Path::new(".") } else { dir })
                    .map_err(|e| Error::io("read", dir, e))?;
                let resolved = toml::Table::try_from(&spec).expect("a bench spec serialises");
                (CellKind::BenchProblems, "bench-problems".to_string(), Some(d), resolved)
            }
            _ => {
                return Err(input(format!(
                    "sweep {name}: expected either base = \"EXPERIMENT\" (experiment cells) or a [bench] table (solver timing cells), not both or neither"
                )))
            }
        };
        let mut resolved = resolved;
        let mut set = Vec::new();
        flatten("", 0, &file.set, &mut set).map_err(|e| e.context(format!("sweep {name}: set")))?;
        for (k, v) in &set {
            set_key(&mut resolved, k, v, &format!("sweep {name}: set"))?;
        }
        let factors = typed_factors(name, &file.factors, &resolved, &set)?;
        Ok(Sweep {
            kind,
            description: file.description,
            base: base_name,
            source_dir,
            resolved_base: resolved,
            factors,
            seeds: file.seeds,
        })
    }

    /// The base experiment (built-in or a file relative to `dir`) as a complete table, with the
    /// folder its relative paths are taken from.
    fn experiment_base(base: &str, name: &str, dir: &Path) -> Result<(Option<PathBuf>, Table)> {
        let builtin = ivf_sim::experiment::BUILTIN
            .iter()
            .find(|(n, _)| *n == base);
        let (base_text, source_dir) = match builtin {
            Some((_, t)) => (t.to_string(), None),
            None => {
                let expected = "expected a built-in experiment (exp1, exp2) or an experiment file (.toml) relative to the sweep file";
                if Path::new(base).extension().is_none_or(|x| x != "toml") {
                    return Err(input(format!(
                        "sweep {name}: base = {:?}: {expected}",
                        ivf_kinematics::input_file::truncated(base, 100)
                    )));
                }
                let p = dir.join(base);
                let t = ivf_kinematics::input_file::read_text(&p).map_err(|e| {
                    input(format!("sweep {name}: base = {base:?}: {expected} ({e})"))
                })?;
                let d = p.parent().map(Path::to_path_buf).unwrap_or_default();
                let d = std::fs::canonicalize(&d).map_err(|e| Error::io("read", &d, e))?;
                (t, Some(d))
            }
        };
        let (e, _) = Experiment::from_toml_with_robot(&base_text, base, source_dir.clone())
            .map_err(|e| input(format!("sweep {name}: base: {e}")))?;
        // The complete schema: every field, defaults included.
        let resolved = toml::Table::try_from(&e)
            .map_err(|e| input(format!("sweep {name}: base {base}: {e}")))?;
        Ok((source_dir, resolved))
    }

    /// Cells of the grid (factors x seeds), refused above [`LARGE_GRID`] unless `allow_large`.
    pub fn cell_count(&self) -> Option<u64> {
        self.factors
            .iter()
            .try_fold(self.seeds.len() as u64, |n, (_, l)| {
                n.checked_mul(l.len() as u64)
            })
    }

    /// The levels of cell `k` in plan order (factors first slowest, seeds innermost).
    pub(super) fn levels_of(&self, mut k: u64) -> (Vec<usize>, u64) {
        let seed = self.seeds[(k % self.seeds.len() as u64) as usize];
        k /= self.seeds.len() as u64;
        let mut index = vec![0; self.factors.len()];
        for (i, (_, l)) in self.factors.iter().enumerate().rev() {
            index[i] = (k % l.len() as u64) as usize;
            k /= l.len() as u64;
        }
        (index, seed)
    }

    /// Resolve one cell, given each factor's level by its place in the factor's list: the base
    /// with those levels and the seed, checked as an experiment file (or timing configuration).
    pub fn resolve(&self, index: &[usize], seed: u64) -> Result<Cell> {
        if index.len() != self.factors.len()
            || index
                .iter()
                .zip(&self.factors)
                .any(|(&i, (_, l))| i >= l.len())
        {
            return Err(input(format!(
                "cell levels {index:?}: expected one place per factor within its list"
            )));
        }
        let levels: Vec<Value> = index
            .iter()
            .zip(&self.factors)
            .map(|(&i, (_, l))| l[i].clone())
            .collect();
        let levels = levels.as_slice();
        let mut t = self.resolved_base.clone();
        for ((k, _), v) in self.factors.iter().zip(levels) {
            set_key(&mut t, k, v, "factors")?;
        }
        t.insert("seed".into(), Value::Integer(seed as i64));
        let described = || {
            let mut s: Vec<String> = self
                .factors
                .iter()
                .zip(levels)
                .map(|((k, _), v)| format!("{k} = {}", show(v)))
                .collect();
            s.push(format!("seed = {seed}"));
            s.join(", ")
        };
        let text = text_of(&t);
        // The canonical text: what the cell's configuration reads back as.
        let experiment = match self.kind {
            CellKind::Experiment => {
                let (e, _) =
                    Experiment::from_toml_with_robot(&text, &self.base, self.source_dir.clone())
                        .map_err(|e| input(format!("cell {}: {}", described(), e.message)))?;
                // A back-end this build lacks would fail only when the cell runs.
                if let Some(b) = e.backend {
                    b.require()
                        .map_err(|e| input(format!("cell {}: backend: {e}", described())))?;
                }
                toml::to_string(&e).expect("an experiment serialises")
            }
            CellKind::BenchProblems => {
                let b: BenchSpec = toml::from_str(&text)
                    .map_err(|e| input(format!("cell {}: bench: {e}", described())))?;
                b.check(self.source_dir.as_deref())
                    .map_err(|e| e.context(format!("cell {}", described())))?;
                toml::to_string(&b).expect("a bench spec serialises")
            }
        };
        Ok(Cell {
            id: cell_id(&experiment),
            seed,
            levels: levels.to_vec(),
            index: index.to_vec(),
            experiment,
        })
    }

    /// Every cell, in plan order.
    pub fn cells(&self, allow_large: bool) -> Result<Vec<Cell>> {
        let n = self
            .cell_count()
            .filter(|&n| n <= LARGE_GRID || (allow_large && n <= MAX_GRID));
        let Some(n) = n else {
            let count = self
                .cell_count()
                .map_or("more than 2^64".to_string(), |n| n.to_string());
            return Err(input(if allow_large {
                format!("the grid has {count} cells; expected at most {MAX_GRID} even with --allow-large (split the sweep)")
            } else {
                format!("the grid has {count} cells, over {LARGE_GRID}; pass --allow-large to plan it (at most {MAX_GRID})")
            }));
        };
        // Grown as the cells resolve: a grid near the bound is refused by its first bad cell
        // long before it would fill memory.
        let mut cells = Vec::with_capacity(n.min(1 << 16) as usize);
        let mut seen = std::collections::HashMap::new();
        for k in 0..n {
            let (index, seed) = self.levels_of(k);
            let c = self.resolve(&index, seed)?;
            if let Some(j) = seen.insert(c.id.clone(), k) {
                return Err(input(format!(
                    "cells {j} and {k} resolve to the same experiment (id {}); a factor changes nothing there",
                    c.id
                )));
            }
            cells.push(c);
        }
        Ok(cells)
    }
}

/// The id of a resolved experiment text.
pub fn cell_id(experiment: &str) -> super::CellId {
    use sha2::{Digest, Sha256};
    let d = Sha256::digest(experiment.as_bytes());
    let hex: String = d.iter().take(8).map(|b| format!("{b:02x}")).collect();
    super::CellId::parse(&hex).expect("16 hex digits of a digest")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep> {
        Sweep::parse(text, "t.toml", Path::new("."))
    }

    const SMALL: &str = r#"
base = "exp2"
seeds = [1, 2]
[set]
subjects = 2
trials = 1
[factors]
"operator.contact_patience_s.mean" = [1.0, 5]
beta.k = [0.0, 0.2]
"#;

    #[test]
    fn the_grid_is_the_product_of_the_factors_with_seeds_innermost() {
        let s = parse(SMALL).unwrap();
        assert_eq!(s.cell_count(), Some(8));
        let cells = s.cells(false).unwrap();
        let key = |c: &Cell| (show(&c.levels[0]), show(&c.levels[1]), c.seed);
        let got: Vec<_> = cells.iter().map(key).collect();
        assert_eq!(got[0], ("1.0".into(), "0.0".into(), 1));
        assert_eq!(got[1], ("1.0".into(), "0.0".into(), 2));
        assert_eq!(got[2], ("1.0".into(), "0.2".into(), 1));
        // The integer level of a number is taken as the number.
        assert_eq!(got[4], ("5.0".into(), "0.0".into(), 1));
        let e: Experiment = toml::from_str(&cells[5].experiment).unwrap();
        assert_eq!((e.subjects, e.trials, e.seed), (2, 1, 2));
        assert_eq!(e.operator.contact_patience_s.mean, 5.0);
        // Ids are stable and distinct.
        assert_eq!(cells[5].id, cell_id(&cells[5].experiment));
        assert_eq!(
            parse(SMALL).unwrap().cells(false).unwrap()[5].id,
            cells[5].id
        );
        let mut ids: Vec<_> = cells.iter().map(|c| &c.id).collect();
        ids.dedup();
        assert_eq!(ids.len(), 8);
    }

    #[test]
    fn bad_sweeps_are_refused_naming_the_key_and_what_was_expected() {
        let cases = [
            (
                "base = \"exp2\"\nseeds = []\n",
                "seeds = []: expected at least one seed",
            ),
            (
                "base = \"exp9\"\nseeds = [1]\n",
                "base = \"exp9\": expected a built-in",
            ),
            (
                "base = \"exp2\"\nseeds = [1]\n[factors]\n\"operator.patience\" = [1.0]\n",
                "the experiment has no key operator.patience; expected one of",
            ),
            (
                "base = \"exp2\"\nseeds = [1]\n[factors]\nsubjects = [2.5]\n",
                "subjects = 2.5: expected an integer",
            ),
            (
                "base = \"exp2\"\nseeds = [1]\n[factors]\nsubjects = []\n",
                "subjects = []: expected at least one level",
            ),
            (
                "base = \"exp2\"\nseeds = [1]\n[factors]\nsubjects = 3\n",
                "subjects = 3: expected a list of levels",
            ),
            (
                "base = \"exp2\"\nseeds = [1]\n[set]\nseed = 4\n",
                "`seeds` list",
            ),
            ("base = \"exp2\"\nseeds = [1, 1]\n", "seeds lists 1 twice"),
            (
                "base = \"exp2\"\nseeds = [1]\nsteps = 3\n",
                "unknown field `steps`",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains(want), "{text}: {e}");
        }
        // Ranges are the experiment's own, checked per cell.
        let s = parse("base = \"exp2\"\nseeds = [1]\n[factors]\nsubjects = [2, 0]\n").unwrap();
        let e = s.cells(false).unwrap_err().to_string();
        assert!(
            e.contains("cell subjects = 0, seed = 1") && e.contains("subjects = 0"),
            "{e}"
        );
    }

    #[test]
    fn a_grid_over_the_limit_needs_allow_large() {
        let many: Vec<String> = (0..1001).map(|i| i.to_string()).collect();
        let text = format!(
            "base = \"exp2\"\nseeds = [{}]\n[factors]\n\"beta.k\" = [{}]\n",
            many.join(", "),
            (0..1000)
                .map(|i| format!("{}.5", i))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let s = parse(&text).unwrap();
        assert_eq!(s.cell_count(), Some(1_001_000));
        let e = s.cells(false).unwrap_err().to_string();
        assert!(
            e.contains("1001000 cells") && e.contains("--allow-large"),
            "{e}"
        );
    }
}
