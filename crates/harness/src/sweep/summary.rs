//! `summary.csv` of a merge: per factor level and scheme, the mean, median and IQR of every
//! metric of the trials at that level, and of the paired differences against I-VF (the same
//! subject and trial of the same cell, other scheme minus I-VF) the median, IQR and the share
//! above zero, in long form: one row per factor, level, scheme and metric. Booleans count as
//! 0/1 (the mean is the share of true); undefined values (empty, NaN) are left out and `n`
//! counts the rest (NaN statistics when none is left). A time-out censors a trial's time: in a
//! pair it counts as at least its limit, a tie where its sign is unknown, never left out.
//!
//! Memory: the groups are summarised one factor level at a time, each from its cells' files, so
//! what is held is one level's values, not the sweep's.

use super::cell::{cell_dir, ROWS};
use super::plan::Plan;
use ivf_results::claim::metric_value;
use ivf_results::output::csv_error;
use ivf_results::paired::censored_difference;
use ivf_results::stats::median_iqr;
use ivf_results::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// Columns of a cell's rows that identify a trial rather than measure it.
const IDS: [&str; 5] = ["scheme", "backend", "subject", "trial", "seed"];

/// The values of one factor level: per scheme (in order of appearance) each metric's values, and
/// the paired differences against I-VF.
#[derive(Default)]
struct Level {
    schemes: Vec<String>,
    values: Vec<Vec<Vec<f64>>>,
    diffs: Vec<Vec<Vec<f64>>>,
}

impl Level {
    fn scheme(&mut self, name: &str, metrics: usize) -> usize {
        if let Some(i) = self.schemes.iter().position(|s| s == name) {
            return i;
        }
        self.schemes.push(name.into());
        self.values.push(vec![Vec::new(); metrics]);
        self.diffs.push(vec![Vec::new(); metrics]);
        self.schemes.len() - 1
    }

    /// Add one cell's rows.
    fn add(
        &mut self,
        path: &Path,
        metrics: &[(usize, String)],
        header: &csv::StringRecord,
    ) -> Result<()> {
        let err = csv_error(path);
        let mut r = csv::Reader::from_path(path).map_err(&err)?;
        if r.headers().map_err(&err)? != header {
            return Err(Error::input(format!(
                "{}: its columns differ from the first cell's; cells of one merge must come from one ivf",
                path.display()
            )));
        }
        let col = |name: &str| header.iter().position(|h| h == name).expect("checked");
        let (sc, su, tr) = (col("scheme"), col("subject"), col("trial"));
        // Each metric's censoring flag column (a time's `timed_out`), where it has one.
        let flags: Vec<Option<usize>> = metrics
            .iter()
            .map(|(_, m)| {
                let flag = ivf_results::Metric::from_column(m).and_then(|m| m.censored_by());
                flag.and_then(|f| header.iter().position(|h| h == f))
            })
            .collect();
        let mut ivf: HashMap<(String, String), (Vec<f64>, Vec<bool>)> = HashMap::new();
        let mut others = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(&err)?;
            let v: Vec<f64> = metrics
                .iter()
                .map(|(i, _)| metric_value(&rec[*i]))
                .collect();
            let s = self.scheme(&rec[sc], metrics.len());
            for (m, x) in v.iter().enumerate() {
                self.values[s][m].push(*x);
            }
            let key = (rec[su].to_string(), rec[tr].to_string());
            let c: Vec<bool> = flags
                .iter()
                .map(|f| f.is_some_and(|i| &rec[i] == "true"))
                .collect();
            if &rec[sc] == "ivf" {
                ivf.insert(key, (v, c));
            } else {
                others.push((s, key, (v, c)));
            }
        }
        // A censored time is a bound in its pair, never dropped (censored_difference).
        for (s, key, (v, c)) in others {
            if let Some((base, base_c)) = ivf.get(&key) {
                for m in 0..v.len() {
                    let (d, _) = censored_difference((base[m], base_c[m]), (v[m], c[m]));
                    self.diffs[s][m].push(if v[m].is_finite() && base[m].is_finite() {
                        d
                    } else {
                        f64::NAN
                    });
                }
            }
        }
        Ok(())
    }
}

fn finite(v: &[f64]) -> usize {
    v.iter().filter(|x| x.is_finite()).count()
}

/// Write `summary.csv` at `out` from the cells of `plan` in `dir` that `included` marks; the
/// rows written.
pub fn write(dir: &Path, plan: &Plan, included: &[bool], out: &Path) -> Result<usize> {
    let err = csv_error(out);
    let mut w = csv::Writer::from_path(out).map_err(&err)?;
    w.write_record([
        "factor",
        "level",
        "scheme",
        "metric",
        "n",
        "mean",
        "median",
        "q25",
        "q75",
        "paired_n",
        "paired_diff_median",
        "paired_diff_q25",
        "paired_diff_q75",
        "paired_share_positive",
    ])
    .map_err(&err)?;
    let first = plan
        .cells
        .iter()
        .zip(included)
        .find(|(_, &i)| i)
        .map(|(c, _)| c);
    let Some(first) = first else {
        w.flush().map_err(|e| Error::io("write", out, e))?;
        return Ok(0);
    };
    let p = cell_dir(dir, &first.id).join(ROWS);
    let header = csv::Reader::from_path(&p)
        .map_err(csv_error(&p))?
        .headers()
        .map_err(csv_error(&p))?
        .clone();
    for id in ["scheme", "subject", "trial"] {
        if !header.iter().any(|h| h == id) {
            return Err(Error::input(format!("{}: no column {id}", p.display())));
        }
    }
    let metrics: Vec<(usize, String)> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| !IDS.contains(h))
        .map(|(i, h)| (i, h.to_string()))
        .collect();
    // Without factors, one group: the whole sweep.
    let factors: Vec<Option<usize>> = if plan.factors.is_empty() {
        vec![None]
    } else {
        (0..plan.factors.len()).map(Some).collect()
    };
    let mut rows = 0;
    for f in factors {
        let mut levels: Vec<&str> = Vec::new();
        for c in &plan.cells {
            let l = f.map_or("", |f| c.levels[f].as_str());
            if !levels.contains(&l) {
                levels.push(l);
            }
        }
        for level in levels {
            let mut g = Level::default();
            for (c, _) in plan.cells.iter().zip(included).filter(|(_, &i)| i) {
                if f.is_none_or(|f| c.levels[f] == level) {
                    g.add(&cell_dir(dir, &c.id).join(ROWS), &metrics, &header)?;
                }
            }
            let factor = f.map_or("", |f| plan.factors[f].as_str());
            for (s, scheme) in g.schemes.iter().enumerate() {
                for (m, (_, metric)) in metrics.iter().enumerate() {
                    let (md, q1, q3) = median_iqr(&g.values[s][m]);
                    let d = &g.diffs[s][m];
                    let paired: [String; 5] = if scheme == "ivf" {
                        Default::default()
                    } else {
                        let (dm, d1, d3) = median_iqr(d);
                        let nd = finite(d);
                        let pos = d.iter().filter(|x| **x > 0.0).count() as f64 / nd as f64;
                        let [a, b, c, e] = [dm, d1, d3, pos].map(|x| x.to_string());
                        [nd.to_string(), a, b, c, e]
                    };
                    let v = &g.values[s][m];
                    let n = finite(v);
                    let mean = v.iter().filter(|x| x.is_finite()).sum::<f64>() / n as f64;
                    let stats = [mean, md, q1, q3].map(|x| x.to_string());
                    let n = n.to_string();
                    w.write_record(
                        [factor, level, scheme.as_str(), metric.as_str(), n.as_str()]
                            .into_iter()
                            .chain(stats.iter().map(String::as_str))
                            .chain(paired.iter().map(String::as_str)),
                    )
                    .map_err(&err)?;
                    rows += 1;
                }
            }
        }
    }
    w.flush().map_err(|e| Error::io("write", out, e))?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fixture::{planned, SMALL};

    #[test]
    fn the_summary_has_a_row_per_level_scheme_and_metric() {
        let p = planned(SMALL);
        for k in 0..p.plan.cells.len() {
            crate::sweep::cell::run(&p.dir, &p.plan, k, "0/1").unwrap();
        }
        let out = p.tmp.path().join("summary.csv");
        let rows = write(&p.dir, &p.plan, &[true, true], &out).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let body: Vec<&str> = lines.collect();
        assert_eq!(body.len(), rows);
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (level, scheme, metric) = (col("level"), col("scheme"), col("metric"));
        // Both levels of beta.k, each with every scheme of exp2 and its time.
        for k in ["0.0", "0.2"] {
            let at: Vec<Vec<&str>> = body
                .iter()
                .map(|l| l.split(',').collect::<Vec<_>>())
                .filter(|r| r[level] == k)
                .collect();
            assert!(!at.is_empty(), "level {k}");
            assert!(at
                .iter()
                .any(|r| r[scheme] == "ivf" && r[metric] == "time_s"));
        }
        // Left out, a cell contributes nothing.
        let fewer = write(&p.dir, &p.plan, &[true, false], &out).unwrap();
        assert!(fewer < rows);
    }
}
