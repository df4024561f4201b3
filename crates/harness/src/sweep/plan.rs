//! `plan.json`: a sweep expanded into its cells, written once into the sweep folder. Every
//! later step (run, status, merge, slurm) reads the cells from it, not from the sweep file.

use super::spec::{show, Cell, CellKind, Sweep};
use crate::output::{OutputDir, OutputOptions};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format marker of `plan.json`.
pub const PLAN_FORMAT: &str = "ivf-sweep-plan/1";
/// The plan's file name in the sweep folder.
pub const PLAN: &str = "plan.json";

/// One cell as the plan lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedCell {
    /// Stable id (the hash of the resolved experiment).
    pub id: String,
    /// Seed.
    pub seed: u64,
    /// The level of each factor, as text (TOML for non-strings), in factor order.
    pub levels: Vec<String>,
    /// The resolved experiment, or timing configuration (TOML).
    pub experiment: String,
}

fn experiment_kind() -> String {
    CellKind::Experiment.name().into()
}

/// A planned sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Cells in plan order.
    pub cells: Vec<PlannedCell>,
    /// The `ivf` that planned it (version and commit).
    pub ivf: String,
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
            seeds: sweep.seeds.clone(),
            cells: cells
                .into_iter()
                .map(|c| PlannedCell {
                    id: c.id,
                    seed: c.seed,
                    levels: c.levels.iter().map(show).collect(),
                    experiment: c.experiment,
                })
                .collect(),
            ivf: crate::provenance::VERSION.into(),
        }
    }

    /// Read `DIR/plan.json`.
    pub fn load(dir: &Path) -> Result<Self> {
        let p = dir.join(PLAN);
        let text = std::fs::read_to_string(&p).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::input(format!(
                    "{}: no {PLAN}; expected a sweep folder made by `ivf sweep plan SWEEP.toml --out {}`",
                    dir.display(),
                    dir.display()
                ))
            } else {
                Error::io("read", &p, e)
            }
        })?;
        let plan: Plan = serde_json::from_str(&text)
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
                plan.format
            )));
        }
        Ok(plan)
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
        out.finish_with(serde_json::json!({
            "cells": self.cells.len(),
            "factors": self.factors,
            "seeds": self.seeds,
        }))?;
        Ok(true)
    }
}
