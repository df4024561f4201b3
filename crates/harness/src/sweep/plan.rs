//! `plan.json`: a sweep expanded into its cells, written once into the sweep folder. Every
//! later step (run, status, merge, slurm) reads the cells from it, not from the sweep file.

use super::cell_id::CellId;
use super::spec::{show, typed_factors, Cell, CellKind, Sweep, SweepFile};
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format marker of `plan.json`.
pub const PLAN_FORMAT: &str = "ivf-sweep-plan/1";
/// The plan's file name in the sweep folder.
pub const PLAN: &str = "plan.json";

/// One cell as the plan lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedCell {
    /// Stable id (the hash of the resolved experiment), checked when the plan is read.
    pub id: CellId,
    /// Seed.
    pub seed: u64,
    /// The level of each factor, as text (TOML for non-strings), in factor order.
    pub levels: Vec<String>,
    /// Each level's place in its factor's list (what the cell is resolved from).
    pub index: Vec<usize>,
}

fn experiment_kind() -> String {
    CellKind::Experiment.name().into()
}

/// A planned sweep: the base configuration and the factors' levels once, and per cell its
/// levels and seed (a cell's experiment is resolved from them when it runs, and checked against
/// its id), so the plan grows by about 100 bytes a cell.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// What the cells run: `experiment` or `bench-problems` ([`CellKind`]).
    #[serde(default = "experiment_kind")]
    pub kind: String,
    /// The sweep file's text.
    pub sweep: String,
    /// The sweep file as given to `ivf sweep plan`.
    pub sweep_file: String,
    /// The base experiment as the sweep names it.
    pub base: String,
    /// Where the base's relative robot paths are taken from (absolute; none for a built-in).
    pub source_dir: Option<PathBuf>,
    /// The factors' dotted keys.
    pub factors: Vec<String>,
    /// Each factor's levels, as TOML values.
    pub factor_levels: Vec<Vec<String>>,
    /// The base configuration with the sweep's `[set]` applied (TOML; every key of the schema).
    pub resolved_base: String,
    /// What the sweep file says it asks.
    #[serde(default)]
    pub description: String,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Cells in plan order.
    pub cells: Vec<PlannedCell>,
    /// The `ivf` that planned it (version and commit).
    pub ivf: String,
    /// The sweep rebuilt from the plan, to resolve cells.
    #[serde(skip)]
    rebuilt: std::sync::OnceLock<Sweep>,
}

impl Plan {
    /// The plan of `sweep` whose cells are `cells`.
    pub fn new(sweep: &Sweep, text: &str, file: &str, cells: Vec<Cell>) -> Self {
        Plan {
            format: PLAN_FORMAT.into(),
            kind: sweep.kind.name().into(),
            sweep: text.into(),
            sweep_file: file.into(),
            base: sweep.base.clone(),
            source_dir: sweep.source_dir.clone(),
            factors: sweep.factors.iter().map(|(k, _)| k.clone()).collect(),
            factor_levels: sweep
                .factors
                .iter()
                .map(|(_, l)| l.iter().map(|v| v.to_string()).collect())
                .collect(),
            resolved_base: toml::to_string(&sweep.resolved_base).expect("a table serialises"),
            description: sweep.description.clone(),
            seeds: sweep.seeds.clone(),
            cells: cells
                .into_iter()
                .map(|c| PlannedCell {
                    id: c.id,
                    seed: c.seed,
                    levels: c.levels.iter().map(show).collect(),
                    index: c.index,
                })
                .collect(),
            ivf: ivf_results::provenance::VERSION.into(),
            rebuilt: std::sync::OnceLock::new(),
        }
    }

    /// Read `DIR/plan.json`: a regular file, unchanged since `ivf sweep plan` wrote it (the
    /// SHA-256 its folder's manifest lists), its cell ids checked, and its factors, levels,
    /// seeds and cells the ones the sweep text it embeds gives.
    pub fn load(dir: &Path) -> Result<Self> {
        let p = dir.join(PLAN);
        if p.symlink_metadata().is_err() {
            return Err(Error::input(format!(
                "{}: no {PLAN}; expected a sweep folder made by `ivf sweep plan SWEEP.toml --out {}`",
                dir.display(),
                dir.display()
            )));
        }
        let bytes = ivf_kinematics::input_file::read_bytes(&p)
            .map_err(|e| Error::input(format!("{e}; expected the plan of `ivf sweep plan`")))?;
        verify_listed(dir, &bytes)?;
        let plan: Plan = serde_json::from_slice(&bytes)
            .map_err(|e| Error::input(format!("{}: not a sweep plan ({e})", p.display())))?;
        if CellKind::parse(&plan.kind).is_none() {
            return Err(Error::input(format!(
                "{}: kind {:?}, expected experiment or bench-problems",
                p.display(),
                plan.kind
            )));
        }
        if plan.format != PLAN_FORMAT {
            return Err(Error::input(format!(
                "{}: format {:?}, expected {PLAN_FORMAT:?}",
                p.display(),
                ivf_kinematics::input_file::truncated(&plan.format, 40)
            )));
        }
        plan.check_grid()
            .map_err(|e| e.context(format!("{}", p.display())))?;
        Ok(plan)
    }

    /// The factors, levels, seeds and cells recomputed from the embedded sweep text and the
    /// resolved base, refused where the plan says otherwise (a label that is not what its cell
    /// runs, a cell out of its place, an id twice).
    fn check_grid(&self) -> Result<()> {
        let bad = |what: String| Error::input(format!("{what}; plan the sweep again"));
        let file: SweepFile = toml::from_str(&self.sweep)
            .map_err(|_| bad("its sweep text is not a sweep file".into()))?;
        let base: toml::Table = toml::from_str(&self.resolved_base)
            .map_err(|_| bad("its resolved_base is not TOML".into()))?;
        let mut set = Vec::new();
        super::spec::flatten("", 0, &file.set, &mut set)?;
        let factors = typed_factors("in the plan", &file.factors, &base, &set)?;
        let keys: Vec<&String> = factors.iter().map(|(k, _)| k).collect();
        if keys != self.factors.iter().collect::<Vec<_>>() {
            return Err(bad("its factors are not the sweep text's".into()));
        }
        for ((k, levels), listed) in factors.iter().zip(&self.factor_levels) {
            let text: Vec<String> = levels.iter().map(|v| v.to_string()).collect();
            if &text != listed {
                return Err(bad(format!("the levels of {k} are not the sweep text's")));
            }
        }
        if file.seeds != self.seeds {
            return Err(bad("its seeds are not the sweep text's".into()));
        }
        let sweep = Sweep {
            kind: self.cell_kind(),
            description: String::new(),
            base: self.base.clone(),
            source_dir: None,
            resolved_base: toml::Table::new(),
            factors,
            seeds: file.seeds,
        };
        let n = sweep.cell_count();
        if n != Some(self.cells.len() as u64) {
            return Err(bad(format!(
                "it lists {} cells where its grid has {}",
                self.cells.len(),
                n.map_or("more than 2^64".into(), |n| n.to_string())
            )));
        }
        let mut seen = std::collections::HashSet::with_capacity(self.cells.len());
        for (k, c) in self.cells.iter().enumerate() {
            let (index, seed) = sweep.levels_of(k as u64);
            let levels: Vec<String> = index
                .iter()
                .zip(&sweep.factors)
                .map(|(&i, (_, l))| show(&l[i]))
                .collect();
            if c.index != index || c.seed != seed || c.levels != levels {
                return Err(bad(format!(
                    "cell {k} ({}) does not stand at its place in the grid (levels, seed or index changed)",
                    c.id
                )));
            }
            if !seen.insert(&c.id) {
                return Err(bad(format!("cell id {} is listed twice", c.id)));
            }
        }
        Ok(())
    }

    /// The sweep this plan was made from.
    fn sweep(&self) -> Result<&Sweep> {
        if let Some(s) = self.rebuilt.get() {
            return Ok(s);
        }
        let bad = |what: String| Error::input(format!("{PLAN}: {what}; plan the sweep again"));
        let base: toml::Table =
            toml::from_str(&self.resolved_base).map_err(|e| bad(format!("resolved_base: {e}")))?;
        if self.factor_levels.len() != self.factors.len() {
            return Err(bad("factors and factor_levels differ in length".into()));
        }
        let mut factors = Vec::with_capacity(self.factors.len());
        for (k, levels) in self.factors.iter().zip(&self.factor_levels) {
            let mut values = Vec::with_capacity(levels.len());
            for l in levels {
                let t: toml::Table = toml::from_str(&format!("v = {l}"))
                    .map_err(|e| bad(format!("a level of {k}: {e}")))?;
                values.push(t["v"].clone());
            }
            factors.push((k.clone(), values));
        }
        let s = Sweep {
            kind: self.cell_kind(),
            description: self.description.clone(),
            base: self.base.clone(),
            source_dir: self.source_dir.clone(),
            resolved_base: base,
            factors,
            seeds: self.seeds.clone(),
        };
        Ok(self.rebuilt.get_or_init(|| s))
    }

    /// Cell `k`'s resolved configuration (an experiment or a timing configuration, TOML),
    /// checked to be the one that was planned.
    pub fn config(&self, k: usize) -> Result<String> {
        let c = self.cells.get(k).ok_or_else(|| {
            Error::input(format!("cell {k}: the plan has {} cells", self.cells.len()))
        })?;
        let cell = self.sweep()?.resolve(&c.index, c.seed)?;
        if cell.id != c.id {
            return Err(Error::input(format!(
                "cell {}: this ivf ({}) resolves the cell differently from the ivf that planned it ({}); plan the sweep again with this ivf into a new folder",
                c.id,
                ivf_results::provenance::VERSION,
                self.ivf
            )));
        }
        Ok(cell.experiment)
    }

    /// What the cells run.
    pub fn cell_kind(&self) -> CellKind {
        CellKind::parse(&self.kind).expect("checked on load")
    }

    /// Whether `other` has the same cells (the same experiments and seeds, in the same order).
    pub fn same_cells(&self, other: &Plan) -> bool {
        self.factors == other.factors
            && self.cells.len() == other.cells.len()
            && self
                .cells
                .iter()
                .zip(&other.cells)
                .all(|(a, b)| a.id == b.id)
    }

    /// Write the plan into `dir`: a new or empty folder gets it whole (with a manifest); a
    /// folder with the same plan is left as it is (`Ok(false)`); anything else is refused.
    pub fn write(&self, dir: &Path) -> Result<bool> {
        let non_empty = std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some());
        if non_empty {
            return match Plan::load(dir) {
                Ok(old) if old.same_cells(self) => Ok(false),
                Ok(old) => Err(Error::input(format!(
                    "--out {}: holds another sweep's plan ({} cells over {}, from {}); choose another folder (nothing was changed)",
                    dir.display(),
                    old.cells.len(),
                    if old.factors.is_empty() { "no factors".to_string() } else { old.factors.join(", ") },
                    old.sweep_file
                ))),
                Err(_) => Err(Error::input(format!(
                    "--out {}: folder is not empty and holds no sweep plan; choose an empty or new folder (nothing was changed)",
                    dir.display()
                ))),
            };
        }
        let out = OutputDir::create(dir, &OutputOptions::new("sweep plan", false))?;
        let text = serde_json::to_string_pretty(self).expect("a plan serialises");
        out.write(PLAN, text + "\n")?;
        out.finish_with(&PlanDetails {
            cells: self.cells.len(),
            factors: self.factors.clone(),
            seeds: self.seeds.clone(),
        })?;
        Ok(true)
    }
}

/// What a sweep folder's manifest (of `ivf sweep plan`) records beside `plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanDetails {
    /// Cells of the grid.
    pub cells: usize,
    /// Its factors.
    pub factors: Vec<String>,
    /// Its seeds.
    pub seeds: Vec<u64>,
}

impl ivf_results::manifest::Details for PlanDetails {
    const SCHEMA: &'static str = "ivf-sweep-plan/1";
}

/// `plan.json`'s bytes against the SHA-256 the sweep folder's manifest (of `ivf sweep plan`)
/// lists for it.
fn verify_listed(dir: &Path, bytes: &[u8]) -> Result<()> {
    let shown = dir.join(PLAN);
    let Some((kind, listed)) = ivf_results::output::read_manifest(dir) else {
        return Err(Error::input(format!(
            "{}: its folder has no manifest of `ivf sweep plan`; expected a sweep folder made by it",
            shown.display()
        )));
    };
    let sha = ivf_results::output::sha256_hex(bytes);
    let ok = kind == "sweep plan"
        && listed
            .iter()
            .any(|l| l.path == PLAN && l.bytes == bytes.len() as u64 && l.sha256 == sha);
    if ok {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{}: changed since `ivf sweep plan` wrote it (not the SHA-256 its manifest lists); plan the sweep again into a new folder",
            shown.display()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loaded_plan_resolves_every_cell_to_its_planned_experiment() {
        let text = "base = \"exp2\"\nseeds = [1, 2]\n[set]\nsubjects = 2\n[factors]\n\"operator.grip\" = [\"fixed-offset\", \"free-lever\"]\n\"beta.k\" = [0.0, 0.2, 0.4]\n";
        let s = Sweep::parse(text, "t.toml", Path::new(".")).unwrap();
        let cells = s.cells(false).unwrap();
        let expected: Vec<String> = cells.iter().map(|c| c.experiment.clone()).collect();
        let plan = Plan::new(&s, text, "t.toml", cells);
        let json = serde_json::to_string(&plan).unwrap();
        let back: Plan = serde_json::from_str(&json).unwrap();
        assert!(back.same_cells(&plan));
        for (k, e) in expected.iter().enumerate() {
            assert_eq!(&back.config(k).unwrap(), e, "cell {k}");
        }
        // About 100 bytes a cell beside the base: the experiments are not stored.
        assert!(
            json.len() < plan.resolved_base.len() + text.len() + 200 * plan.cells.len(),
            "{}",
            json.len()
        );
        // A plan whose cell does not resolve to its id is refused.
        let mut bad: Plan = serde_json::from_str(&json).unwrap();
        bad.cells[0].id = CellId::parse("0000000000000000").unwrap();
        let e = bad.config(0).unwrap_err().to_string();
        assert!(e.contains("resolves the cell differently"), "{e}");
    }
}
