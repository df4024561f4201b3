//! `ivf sweep merge`: every cell's rows in one tidy table, `sweep.csv`: one row per trial with
//! the cell id, the experiment's seed (`experiment_seed`: the rows' own `seed` column is each
//! trial's noise seed) and one column per factor (named by its dotted key) before the
//! experiment's own columns, in plan order. The rows are streamed: memory does not grow with
//! the number of cells. Beside it, [`summary.csv`](super::summary).

use super::cell::{self, CellState};
use super::plan::Plan;
use super::spec::CellKind;
use ivf_results::manifest::FileRows;
use ivf_results::output::{csv_error, OutputDir, OutputOptions};
use ivf_results::{Error, Result};
use std::path::Path;

/// The kind of a merged output folder.
pub const MERGE_KIND: &str = "sweep merge";

/// What a merge wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Merged {
    /// Cells merged.
    pub cells: usize,
    /// Trial rows written.
    pub rows: usize,
    /// Cells left out (with `partial`).
    pub missing: Vec<String>,
    /// Cells left out (with `partial`) because they do not match their manifests.
    pub broken: Vec<String>,
}

impl Merged {
    /// The merge into `out` as text: what was merged, and what was left out and why.
    pub fn text(&self, out: &Path) -> String {
        let mut text = format!(
            "merged {} cells ({} rows) into {}",
            self.cells,
            self.rows,
            out.join("sweep.csv").display()
        );
        if !self.broken.is_empty() {
            text += &format!(
                "\nleft out {} cells that do not match their manifests:\n{}",
                self.broken.len(),
                self.broken.join("\n")
            );
        }
        if !self.missing.is_empty() {
            text += &format!(
                "\nleft out {} missing cells: {}",
                self.missing.len(),
                self.missing.join(", ")
            );
        }
        text
    }
}

/// What a merged folder's manifest records.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MergeDetails {
    /// The sweep folder merged.
    pub sweep: String,
    /// Its sweep file.
    pub sweep_file: String,
    /// Its factors.
    pub factors: Vec<String>,
    /// Cells merged.
    pub cells: usize,
    /// Rows of `sweep.csv`.
    pub rows: usize,
    /// Cells missing (left out with `--partial`).
    pub missing: Vec<String>,
    /// Cells that did not match their manifests (left out with `--partial`).
    pub broken: Vec<String>,
    /// What the cells hold (`experiment`, `bench-problems`).
    pub cell_kind: String,
    /// The CPU models of timing cells.
    pub cpus: Vec<String>,
    /// The files with their rows.
    pub files: Vec<FileRows>,
}

impl ivf_results::manifest::Details for MergeDetails {
    const SCHEMA: &'static str = "ivf-sweep-merge/1";
}

/// Merge the sweep in `dir` into `out` (written whole; an earlier merge of ours there is
/// replaced). Missing cells are refused unless `partial`, which lists them in the manifest.
/// Timing cells measured on different CPU models are refused unless `mix_hosts` (their wall
/// times do not compare); their rows carry a `cpu` column after the factors.
pub fn merge(dir: &Path, out: &Path, partial: bool, mix_hosts: bool) -> Result<Merged> {
    let plan = Plan::load(dir)?;
    let kind = plan.cell_kind();
    let (mut missing, mut broken, mut included) =
        (Vec::new(), Vec::new(), Vec::with_capacity(plan.cells.len()));
    for c in &plan.cells {
        let state = cell::state(dir, plan.cell_kind(), c);
        included.push(state == CellState::Done);
        match state {
            CellState::Done => {}
            CellState::Missing(_) => missing.push(c.id.to_string()),
            CellState::Broken(why) => broken.push(why),
        }
    }
    if !broken.is_empty() && !partial {
        return Err(Error::input(format!(
            "{}: {} cells do not match their manifests, so their rows are not what was run (left untouched):\n{}\nmove them away and run them again, or pass --partial to merge the others",
            dir.display(),
            broken.len(),
            broken.join("\n")
        )));
    }
    if !missing.is_empty() && !partial {
        let shown: Vec<&str> = missing.iter().take(10).map(String::as_str).collect();
        return Err(Error::input(format!(
            "{}: {} of {} cells are missing ({}{}); run them (`ivf sweep run`), or pass --partial to merge the others",
            dir.display(),
            missing.len(),
            plan.cells.len(),
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        )));
    }
    let timing = kind == CellKind::BenchProblems;
    let mut cpus: Vec<String> = Vec::with_capacity(if timing { plan.cells.len() } else { 0 });
    if timing {
        for (c, _) in plan.cells.iter().zip(&included).filter(|(_, &i)| i) {
            cpus.push(cell::cpu_of(dir, &c.id).unwrap_or_else(|| "unknown".into()));
        }
        let mut models: Vec<&String> = cpus.iter().collect();
        models.sort();
        models.dedup();
        if models.len() > 1 && !mix_hosts {
            let shown: Vec<&str> = models.iter().map(|m| m.as_str()).collect();
            return Err(Error::input(format!(
                "{}: its timing cells ran on {} CPU models ({}); wall times from different CPUs do not compare in one table: merge one model's cells (run the shards on one kind of node), or pass --mix-hosts",
                dir.display(),
                models.len(),
                shown.join("; ")
            )));
        }
    }
    ivf_results::output::refuse_links_below(dir, out)?;
    let target = OutputDir::create(
        out,
        &OutputOptions::new(MERGE_KIND, true).protecting(&dir.join(cell::CELLS)),
    )?;
    let path = target.path("sweep.csv");
    let err = csv_error(&path);
    let mut w = csv::Writer::from_path(&path).map_err(&err)?;
    let mut header: Option<csv::StringRecord> = None;
    let mut rows = 0;
    let mut record = csv::StringRecord::new();
    for (n, (c, _)) in plan
        .cells
        .iter()
        .zip(&included)
        .filter(|(_, &i)| i)
        .enumerate()
    {
        let p = cell::cell_dir(dir, &c.id).join(cell::rows_file(kind));
        let rerr = csv_error(&p);
        let mut r = csv::Reader::from_path(&p).map_err(&rerr)?;
        let h = r.headers().map_err(&rerr)?.clone();
        match &header {
            None => {
                let mut first = vec!["cell".to_string(), "experiment_seed".to_string()];
                first.extend(plan.factors.iter().cloned());
                if timing {
                    first.push("cpu".into());
                }
                first.extend(h.iter().map(str::to_string));
                w.write_record(&first).map_err(&err)?;
                header = Some(h);
            }
            Some(h0) if *h0 != h => {
                return Err(Error::input(format!(
                    "{}: its columns differ from the first cell's; cells of one merge must come from one ivf",
                    p.display()
                )))
            }
            Some(_) => {}
        }
        let seed = c.seed.to_string();
        while r.read_record(&mut record).map_err(&rerr)? {
            let lead = [c.id.as_str(), seed.as_str()];
            let cpu = cpus.get(n).map(String::as_str);
            let fields = lead
                .into_iter()
                .chain(c.levels.iter().map(String::as_str))
                .chain(cpu)
                .chain(record.iter());
            w.write_record(fields).map_err(&err)?;
            rows += 1;
        }
    }
    let cells = plan.cells.len() - missing.len() - broken.len();
    w.flush().map_err(|e| Error::io("write", &path, e))?;
    drop(w);
    // The summary is of trial metrics; timing rows are their own table.
    let summary_rows = if timing {
        None
    } else {
        Some(super::summary::write(
            dir,
            &plan,
            &included,
            &target.path("summary.csv"),
        )?)
    };
    let mut files = vec![FileRows::new("sweep.csv", rows)];
    files.extend(summary_rows.map(|n| FileRows::new("summary.csv", n)));
    target.finish_with(&MergeDetails {
        sweep: dir.display().to_string(),
        sweep_file: plan.sweep_file.clone(),
        factors: plan.factors.clone(),
        cells,
        rows,
        missing: missing.clone(),
        broken: broken.clone(),
        cell_kind: kind.name().into(),
        cpus: if timing {
            cpus.iter()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .cloned()
                .collect()
        } else {
            Vec::new()
        },
        files,
    })?;
    Ok(Merged {
        cells,
        rows,
        missing,
        broken,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};
    use ivf_results::manifest::Manifest;

    #[test]
    fn a_merge_needs_every_cell_unless_partial_and_is_the_same_bytes_twice() {
        let p = planned(SMALL);
        let out = p.tmp.path().join("merged");
        cell::run(&p.dir, &p.plan, 0, "0/1").unwrap();
        let e = merge(&p.dir, &out, false, false).unwrap_err().to_string();
        assert!(e.contains("missing"), "{e}");
        let m = merge(&p.dir, &out, true, false).unwrap();
        assert_eq!((m.cells, m.missing.len()), (1, 1));
        assert!(m.text(&out).contains("left out 1 missing cells"));
        cell::run(&p.dir, &p.plan, 1, "0/1").unwrap();
        let m = merge(&p.dir, &out, false, false).unwrap();
        let first = std::fs::read(out.join("sweep.csv")).unwrap();
        // One header, then each cell's rows behind its id, seed and levels.
        let per_cell: usize = p
            .plan
            .cells
            .iter()
            .map(|c| {
                let rows = cell::cell_dir(&p.dir, &c.id).join(cell::ROWS);
                std::fs::read_to_string(rows).unwrap().lines().count() - 1
            })
            .sum();
        assert_eq!((m.cells, m.rows), (2, per_cell));
        assert_eq!(
            String::from_utf8_lossy(&first).lines().count(),
            per_cell + 1
        );
        let typed = Manifest::<MergeDetails>::read(&out).unwrap();
        assert_eq!((typed.details.cells, typed.details.rows), (2, per_cell));
        merge(&p.dir, &out, false, false).unwrap();
        assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), first);
    }
}
