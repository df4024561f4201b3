//! `ivf sweep verdicts`: the paper's claims (the base experiment's `[[claims]]`) judged on every
//! distinct cell of one or more sweeps, each cell a seed and a parameter level, at the subject
//! level ([`ivf_results::claim`]); then per factor level with the subjects of all its seeds
//! pooled ([`ivf_results::claim::pool`]), and across levels with a label that says why a claim
//! does not hold where it does not ([`ivf_results::claim::label`]).
//!
//! Output (written whole): `verdicts.csv`, one row per claim and distinct cell; `levels.csv`,
//! one row per claim and level (the pooled effect, its interval and verdict); `verdicts.md`, the
//! summary table per experiment, then per claim its levels and their seeds.

use super::cell::{self, CellState, ROWS};
use super::plan::Plan;
use ivf_results::claim::label::{self, Label};
use ivf_results::claim::pool::{self, ClaimData};
use ivf_results::claim::Claim;
use ivf_results::claim::{evaluate_data, TrialTable, Verdict};
use ivf_results::manifest::FileRows;
use ivf_results::output::{sha256_hex, OutputDir, OutputOptions};
use ivf_results::{Error, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The kind of a verdicts output folder.
pub const VERDICTS_KIND: &str = "sweep verdicts";

/// One claim judged on one cell (a row of `verdicts.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerdictRow {
    /// The base experiment's name.
    pub experiment: String,
    /// The sweep file's stem.
    pub sweep: String,
    /// The cell's factor levels, `key = level` joined by `; ` (empty without factors).
    pub level: String,
    /// The experiment's seed.
    pub seed: u64,
    /// The cell's id.
    pub cell: String,
    /// The operator's push strategy in the cell.
    pub push: String,
    /// The commit of the `ivf` that ran the cell.
    pub commit: String,
    /// The claim's place in the experiment's `[[claims]]`.
    pub claim: usize,
    /// The paper's statement.
    pub paper: String,
    /// The metric (a column of `trials.csv`).
    pub metric: String,
    /// `scheme - against`, or the scheme alone.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// Subjects with a usable trial or pair.
    pub subjects: usize,
    /// Trials or pairs kept.
    pub n: usize,
    /// Pairs (or trials) with a time-out, kept as bounds.
    pub censored: usize,
    /// Of those pairs, the ones of unknown sign, counted as ties.
    pub ties: usize,
    /// The effect: median over subjects (of the paired difference, or of the value).
    pub effect: f64,
    /// Subject bootstrap 95 % interval of the effect.
    pub ci_lo: f64,
    /// Upper end of that interval.
    pub ci_hi: f64,
    /// Exact signed-rank p over subjects (empty for a level claim).
    pub p: f64,
    /// An equivalence claim's margin in the metric's unit (empty for the others).
    pub margin: f64,
    /// The cell's verdict.
    pub verdict: Verdict,
    /// The other sweeps and levels whose cell runs the same resolved experiment (judged once,
    /// here), `sweep [level]` joined by `; `.
    pub also_at: String,
    /// The same, as `(sweep, level)` pairs.
    #[serde(skip)]
    pub also: Vec<(String, String)>,
    /// The claim as the experiment states it.
    #[serde(skip)]
    pub spec: Claim,
    /// The claim's data in the cell, subject by subject (pooled per level).
    #[serde(skip)]
    pub data: ClaimData,
}

/// One claim judged on one factor level, the subjects of all its seeds pooled (a row of
/// `levels.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelRow {
    /// The base experiment's name.
    pub experiment: String,
    /// The claim's place in the experiment's `[[claims]]`.
    pub claim: usize,
    /// The paper's statement.
    pub paper: String,
    /// The metric.
    pub metric: String,
    /// The comparison.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// The sweep file's stem.
    pub sweep: String,
    /// The level's factor settings, `key = level` joined by `; `.
    pub level: String,
    /// The operator's push strategy at the level.
    pub push: String,
    /// Distinct cells pooled (one per seed).
    pub cells: usize,
    /// Their seeds, joined by a space.
    pub seeds: String,
    /// Subjects pooled.
    pub subjects: usize,
    /// The fewest subjects in one cell.
    pub fewest: usize,
    /// Pairs (or trials) pooled.
    pub n: usize,
    /// Pairs (or trials) with a time-out, kept as bounds.
    pub censored: usize,
    /// Of those, the ties.
    pub ties: usize,
    /// The pooled effect ([`pool::effect`]).
    pub effect: f64,
    /// Its 95 % interval, subjects resampled within their seed.
    pub ci_lo: f64,
    /// Upper end of that interval.
    pub ci_hi: f64,
    /// Signed-rank p over the pooled subjects (empty for claims that are not differences).
    pub p: f64,
    /// An equivalence claim's margin in the metric's unit.
    pub margin: f64,
    /// The smallest effect the level could detect ([`ivf_results::stats::detectable_effect`]).
    pub detectable: f64,
    /// What the effect is read against ([`Claim::reference`]): its lower end...
    pub reference_lo: f64,
    /// ...and its upper end.
    pub reference_hi: f64,
    /// The verdict of the interval ([`pool::interval_verdict`]).
    pub verdict: Verdict,
}

impl VerdictRow {
    /// Whether this row stands for the cell at `level` of `sweep` (its own or a duplicate's).
    pub fn at(&self, sweep: &str, level: &str) -> bool {
        (self.sweep == sweep && self.level == level)
            || self.also.iter().any(|(s, l)| s == sweep && l == level)
    }

    /// Every `(sweep, level)` this row stands for, its own first.
    pub fn places(&self) -> impl Iterator<Item = (&str, &str)> {
        std::iter::once((self.sweep.as_str(), self.level.as_str()))
            .chain(self.also.iter().map(|(s, l)| (s.as_str(), l.as_str())))
    }
}

/// One claim over all the levels and cells that judged it.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimSummary {
    /// The base experiment's name.
    pub experiment: String,
    /// The claim's place in the experiment's `[[claims]]`.
    pub claim: usize,
    /// The paper's statement, metric, comparison and expectation.
    pub paper: String,
    /// The metric.
    pub metric: String,
    /// The comparison.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// Supported, contradicted, inconclusive and underpowered distinct cells.
    pub counts: [usize; 4],
    /// The same over the levels (pooled).
    pub level_counts: [usize; 4],
    /// The smallest, median and largest pooled effect over the levels.
    pub effect: (f64, f64, f64),
    /// The seeds judged.
    pub seeds: Vec<u64>,
    /// The claim's label over every level.
    pub label: Label,
    /// The label over the levels of each push strategy.
    pub by_push: Vec<(String, Label)>,
    /// Where the levels do not say what most say, or why the label is what it is.
    pub notes: Vec<String>,
}

/// A long factor level made short for tables: a list of spreads (the grip offset) by its means.
pub fn short_level(level: &str) -> String {
    let level = level.split_whitespace().collect::<Vec<_>>().join(" ");
    if level.starts_with("[{") && level.contains("mean =") {
        let means: Vec<&str> = level
            .split("mean =")
            .skip(1)
            .map(|p| p.split(',').next().unwrap_or("").trim())
            .collect();
        return format!("means [{}]", means.join(", "));
    }
    level
}

/// Factor keys without their section (`operator.gentle_force.mean = 0.4` becomes
/// `gentle_force.mean = 0.4`), each `key = level` of a cell's levels.
pub fn short_key(level: &str) -> String {
    level
        .split("; ")
        .map(|kv| match kv.split_once(" = ") {
            Some((k, v)) => format!("{} = {v}", k.split_once('.').map_or(k, |(_, rest)| rest)),
            None => kv.to_string(),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The claims of a plan's base experiment.
fn claims_of(plan: &Plan, dir: &Path) -> Result<(String, Vec<Claim>)> {
    let bad = |what: String| Error::input(format!("{}: {what}", dir.display()));
    let base: toml::Table = toml::from_str(&plan.resolved_base).map_err(|e| {
        bad(format!(
            "plan.json resolved_base: {e}; plan the sweep again"
        ))
    })?;
    let name = base
        .get("name")
        .and_then(|v| v.as_str())
        .unwrap_or(&plan.base)
        .to_string();
    let claims: Vec<Claim> = match base.get("claims") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e| bad(format!("claims of {}: {e}", plan.base)))?,
        None => Vec::new(),
    };
    if claims.is_empty() {
        return Err(bad(format!(
            "its base experiment {} has no [[claims]]; expected claims to judge (see experiments/exp1.toml)",
            plan.base
        )));
    }
    if plan.cell_kind() != super::spec::CellKind::Experiment {
        return Err(bad(
            "a timing sweep; verdicts are judged on experiment sweeps".to_string(),
        ));
    }
    Ok((name, claims))
}

/// Judge the claims on every cell of the sweeps in `dirs` at significance `alpha`. Missing
/// cells are refused unless `partial` (they are then left out).
pub fn judge(
    dirs: &[PathBuf],
    alpha: f64,
    partial: bool,
    left_out: &mut Vec<String>,
) -> Result<Vec<VerdictRow>> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Error::input(format!(
            "--alpha {alpha}: expected a significance level in (0, 1)"
        )));
    }
    let mut seen: Vec<PathBuf> = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let canonical = std::fs::canonicalize(dir).map_err(|e| {
            Error::input(format!(
                "{}: {e}; expected a sweep folder made by `ivf sweep plan`",
                dir.display()
            ))
        })?;
        if let Some(i) = seen.iter().position(|d| *d == canonical) {
            return Err(Error::input(format!(
                "{}: the same sweep folder as {} (given twice); expected each sweep once, so that no cell is counted twice",
                dir.display(),
                dirs[i].display()
            )));
        }
        seen.push(canonical);
    }
    let mut out: Vec<VerdictRow> = Vec::new();
    // A cell is judged once: the rows of each distinct resolved experiment (every default
    // written out), by its SHA-256.
    let mut judged: std::collections::HashMap<String, std::ops::Range<usize>> =
        std::collections::HashMap::new();
    for dir in dirs {
        let plan = Plan::load(dir)?;
        let (experiment, claims) = claims_of(&plan, dir)?;
        let sweep = Path::new(&plan.sweep_file)
            .file_stem()
            .map_or_else(|| plan.sweep_file.clone(), |s| s.to_string_lossy().into());
        let (mut missing, mut broken) = (0, Vec::new());
        for (k, c) in plan.cells.iter().enumerate() {
            match cell::state(dir, plan.cell_kind(), c) {
                CellState::Done => {}
                CellState::Missing(_) => {
                    missing += 1;
                    continue;
                }
                CellState::Broken(why) => {
                    broken.push(why);
                    continue;
                }
            }
            let level = plan
                .factors
                .iter()
                .zip(&c.levels)
                .map(|(k, l)| format!("{k} = {}", short_level(l)))
                .collect::<Vec<_>>()
                .join("; ");
            let (e, _, _) = cell::experiment(&plan, k)?;
            let push = e.operator.push.name().to_string();
            let resolved =
                toml::to_string(&e).map_err(|err| Error::input(format!("cell {}: {err}", c.id)))?;
            let key = sha256_hex(resolved.as_bytes());
            if let Some(rows) = judged.get(&key) {
                for r in &mut out[rows.clone()] {
                    let at = if level.is_empty() {
                        sweep.clone()
                    } else {
                        format!("{sweep} [{level}]")
                    };
                    r.also_at = if r.also_at.is_empty() {
                        at
                    } else {
                        format!("{}; {at}", r.also_at)
                    };
                    r.also.push((sweep.clone(), level.clone()));
                }
                continue;
            }
            let first = out.len();
            let commit = commit_of(&cell::cell_dir(dir, &c.id))?;
            let path = cell::cell_dir(dir, &c.id).join(ROWS);
            // The bytes judged are the bytes checked against the manifest.
            let text = cell::verified_rows(dir, plan.cell_kind(), c)?;
            let table = TrialTable::from_csv(&text[..])
                .map_err(|e| Error::input(format!("{}: {}", path.display(), e.0)))?;
            for (k, claim) in claims.iter().enumerate() {
                let rows = table
                    .rows(&claim.metric)
                    .map_err(|e| Error::input(format!("{}: {}", path.display(), e.0)))?;
                let data = pool::data(claim, &rows);
                let o = evaluate_data(claim, &data, alpha);
                out.push(VerdictRow {
                    experiment: experiment.clone(),
                    sweep: sweep.clone(),
                    level: level.clone(),
                    seed: c.seed,
                    cell: c.id.to_string(),
                    push: push.clone(),
                    commit: commit.clone(),
                    claim: k,
                    paper: claim.paper.clone(),
                    metric: claim.metric.clone(),
                    comparison: claim.comparison(),
                    expect: claim.expectation(),
                    subjects: o.subjects,
                    n: o.n,
                    censored: o.censored,
                    ties: o.ties,
                    effect: o.effect,
                    ci_lo: o.ci.0,
                    ci_hi: o.ci.1,
                    p: o.p,
                    margin: o.margin,
                    verdict: o.verdict,
                    also_at: String::new(),
                    also: Vec::new(),
                    spec: claim.clone(),
                    data,
                });
            }
            judged.insert(key, first..out.len());
        }
        if !broken.is_empty() {
            if !partial {
                return Err(Error::input(format!(
                    "{}: {} cells do not match their manifests, so their rows are not what was run (never judged):\n{}\nmove them away and run them again, or pass --partial to judge the others",
                    dir.display(),
                    broken.len(),
                    broken.join("\n")
                )));
            }
            left_out.extend(broken.iter().map(|b| format!("{}: {b}", dir.display())));
        }
        if missing > 0 && !partial {
            return Err(Error::input(format!(
                "{}: {missing} of {} cells are missing; run them (`ivf sweep run`), or pass --partial to judge the others",
                dir.display(),
                plan.cells.len()
            )));
        }
    }
    let mut commits: Vec<&str> = out.iter().map(|r| r.commit.as_str()).collect();
    commits.sort_unstable();
    commits.dedup();
    if commits.len() > 1 {
        return Err(Error::input(format!(
            "the cells were run by {} builds of ivf (commits {}): verdicts judge one build's cells; plan the sweeps into new folders and run them with one ivf",
            commits.len(),
            commits.join(", ")
        )));
    }
    Ok(out)
}

/// The commit in a cell's manifest.
fn commit_of(cell_dir: &Path) -> Result<String> {
    let p = cell_dir.join(ivf_results::output::MANIFEST);
    let v = ivf_results::output::read_manifest_value(cell_dir)
        .ok_or_else(|| Error::input(format!("{}: not a manifest of ours", p.display())))?;
    Ok(v.get("commit")
        .and_then(|c| c.as_str())
        .unwrap_or("unknown")
        .to_string())
}

/// The verdicts by [`verdict_index`].
const VERDICT_NAMES: [&str; 4] = ["supported", "contradicted", "inconclusive", "underpowered"];

fn verdict_index(v: Verdict) -> usize {
    match v {
        Verdict::Supported => 0,
        Verdict::Contradicted => 1,
        Verdict::Inconclusive => 2,
        Verdict::Underpowered => 3,
    }
}

fn counts_text(c: [usize; 4]) -> String {
    let mut parts = Vec::new();
    for (n, what) in c.iter().zip(VERDICT_NAMES) {
        if *n > 0 {
            parts.push(format!("{n} {what}"));
        }
    }
    parts.join(", ")
}

/// The claims of `rows` by (experiment, claim), in order of first appearance, with their rows.
fn by_claim(rows: &[VerdictRow]) -> Vec<Vec<&VerdictRow>> {
    let mut keys: Vec<(&str, usize)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.experiment.as_str(), r.claim)) {
            keys.push((&r.experiment, r.claim));
        }
    }
    keys.into_iter()
        .map(|(e, k)| {
            rows.iter()
                .filter(|r| r.experiment == e && r.claim == k)
                .collect()
        })
        .collect()
}

/// Every `(sweep, level)` the rows stand for, in order of first appearance.
fn places_of<'a>(of: &[&'a VerdictRow]) -> Vec<(&'a str, &'a str)> {
    let mut places: Vec<(&str, &str)> = Vec::new();
    for p in of.iter().flat_map(|r| r.places()) {
        if !places.contains(&p) {
            places.push(p);
        }
    }
    places
}

/// Each claim at each level: the subjects of the level's distinct cells (its seeds) pooled,
/// judged by their interval.
pub fn levels(rows: &[VerdictRow]) -> Vec<LevelRow> {
    let mut out = Vec::new();
    for of in by_claim(rows) {
        let first = of[0];
        for (sweep, level) in places_of(&of) {
            let cells: Vec<&VerdictRow> =
                of.iter().copied().filter(|r| r.at(sweep, level)).collect();
            let data: Vec<&ClaimData> = cells.iter().map(|r| &r.data).collect();
            let mut seeds: Vec<u64> = cells.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            let t = pool::test(&first.spec, &data);
            let nan = f64::NAN;
            let (effect, ci, p, margin) = t.as_ref().map_or((nan, (nan, nan), nan, nan), |t| {
                (t.effect, t.ci, t.p, t.margin)
            });
            let reference = first.spec.reference(margin);
            let mut push: Vec<&str> = cells.iter().map(|r| r.push.as_str()).collect();
            push.sort_unstable();
            push.dedup();
            out.push(LevelRow {
                experiment: first.experiment.clone(),
                claim: first.claim,
                paper: first.paper.clone(),
                metric: first.metric.clone(),
                comparison: first.comparison.clone(),
                expect: first.expect.clone(),
                sweep: sweep.to_string(),
                level: level.to_string(),
                push: push.join(" "),
                cells: cells.len(),
                seeds: seeds
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(" "),
                subjects: t.as_ref().map_or(0, |t| t.subjects),
                fewest: t.as_ref().map_or(0, |t| t.fewest),
                n: t.as_ref().map_or(0, |t| t.n),
                censored: cells.iter().map(|r| r.censored).sum(),
                ties: cells.iter().map(|r| r.ties).sum(),
                effect,
                ci_lo: ci.0,
                ci_hi: ci.1,
                p,
                margin,
                detectable: ivf_results::stats::detectable_effect(ci),
                reference_lo: reference[0],
                reference_hi: reference[1],
                verdict: t.as_ref().map_or(Verdict::Inconclusive, |t| {
                    pool::interval_verdict(&first.spec, t)
                }),
            });
        }
    }
    out
}

/// A level as the label sees it.
fn labelled(l: &LevelRow) -> label::Level {
    label::Level {
        sweep: l.sweep.clone(),
        settings: label::settings(&l.level),
        verdict: l.verdict,
        detectable: l.detectable,
    }
}

/// A level's name in a table: its settings without their sections, joined by `, `, or the
/// sweep's name without factors.
fn level_name(l: &LevelRow) -> String {
    if l.level.is_empty() {
        l.sweep.clone()
    } else {
        short_key(&l.level).replace("; ", ", ")
    }
}

/// Each claim over its cells and levels, in order of first appearance.
pub fn summarise(rows: &[VerdictRow], levels: &[LevelRow]) -> Vec<ClaimSummary> {
    by_claim(rows)
        .into_iter()
        .map(|of| {
            let first = of[0];
            let mut counts = [0; 4];
            for r in &of {
                counts[verdict_index(r.verdict)] += 1;
            }
            let at: Vec<&LevelRow> = levels
                .iter()
                .filter(|l| l.experiment == first.experiment && l.claim == first.claim)
                .collect();
            let mut level_counts = [0; 4];
            for l in &at {
                level_counts[verdict_index(l.verdict)] += 1;
            }
            let mut effects: Vec<f64> = at
                .iter()
                .map(|l| l.effect)
                .filter(|e| !e.is_nan())
                .collect();
            effects.sort_by(f64::total_cmp);
            let effect = if effects.is_empty() {
                (f64::NAN, f64::NAN, f64::NAN)
            } else {
                let mid = ivf_results::stats::median_iqr(&effects).0;
                (effects[0], mid, effects[effects.len() - 1])
            };
            let mut seeds: Vec<u64> = of.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            let outside = first.spec.outside_model.as_deref();
            let all: Vec<label::Level> = at.iter().map(|l| labelled(l)).collect();
            let label = label::label(&all, outside);
            let mut pushes: Vec<&str> = at.iter().map(|l| l.push.as_str()).collect();
            pushes.sort_unstable();
            pushes.dedup();
            let by_push = pushes
                .iter()
                .map(|p| {
                    let of: Vec<label::Level> = at
                        .iter()
                        .filter(|l| l.push == *p)
                        .map(|l| labelled(l))
                        .collect();
                    (p.to_string(), label::label(&of, outside))
                })
                .collect();
            ClaimSummary {
                experiment: first.experiment.clone(),
                claim: first.claim,
                paper: first.paper.clone(),
                metric: first.metric.clone(),
                comparison: first.comparison.clone(),
                expect: first.expect.clone(),
                counts,
                level_counts,
                effect,
                seeds,
                notes: notes(&label, &at, level_counts),
                label,
                by_push,
            }
        })
        .collect()
}

/// What the table says beside a label: the levels that do not say what most say (at most four
/// named), the detectable effect of an underpowered claim, the reason of one outside the model.
fn notes(label: &Label, at: &[&LevelRow], counts: [usize; 4]) -> Vec<String> {
    let mut notes = Vec::new();
    match label {
        Label::OutsideModel(why) => notes.push(why.clone()),
        Label::Underpowered(d) if d.is_finite() => notes.push(format!(
            "detectable at 80 % power: {}",
            signed(*d).trim_start_matches('+')
        )),
        _ => {}
    }
    let common = (0..4).max_by_key(|&i| (counts[i], 4 - i)).unwrap_or(0);
    for (i, what) in VERDICT_NAMES.iter().enumerate() {
        if i == common || counts[i] == 0 {
            continue;
        }
        let names: Vec<String> = at
            .iter()
            .filter(|l| verdict_index(l.verdict) == i)
            .map(|l| level_name(l))
            .collect();
        let shown = names.iter().take(4).cloned().collect::<Vec<_>>().join("; ");
        let more = if names.len() > 4 {
            format!("; +{} more", names.len() - 4)
        } else {
            String::new()
        };
        notes.push(format!(
            "{what} at {} of {} levels: {shown}{more}",
            counts[i],
            at.len()
        ));
    }
    notes
}

fn signed(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.abs() >= 100.0 {
        format!("{x:+.1}")
    } else {
        format!("{x:+.3}")
    }
}

fn letter(v: Verdict) -> &'static str {
    match v {
        Verdict::Supported => "S",
        Verdict::Contradicted => "C",
        Verdict::Inconclusive => "I",
        Verdict::Underpowered => "U",
    }
}

/// The markdown tables: per experiment the summary, one row per claim.
pub fn markdown(rows: &[VerdictRow], levels: &[LevelRow], alpha: f64) -> String {
    let summaries = summarise(rows, levels);
    let mut s = String::new();
    let mut experiments: Vec<&str> = Vec::new();
    for c in &summaries {
        if !experiments.contains(&c.experiment.as_str()) {
            experiments.push(&c.experiment);
        }
    }
    for e in experiments {
        let of: Vec<&ClaimSummary> = summaries.iter().filter(|c| c.experiment == e).collect();
        let seeds = &of[0].seeds;
        let cells = of[0].counts.iter().sum::<usize>();
        let at = of[0].level_counts.iter().sum::<usize>();
        let _ = writeln!(
            s,
            "**{e}**: {cells} distinct cells at {at} levels (seeds {}; a cell two levels share counted once), subjects as the unit; each level pools its seeds' subjects (resampled within their seed) and is judged by its 95 % interval; alpha {alpha} for the cells' own tests.\n",
            seeds
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
        s += "| claim | metric | test | label | levels | pooled effect over levels: min, median, max | by push strategy | where, or why |\n";
        s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
        for c in &of {
            let notes = if c.notes.is_empty() {
                "-".to_string()
            } else {
                c.notes.join("; ")
            };
            let by_push = c
                .by_push
                .iter()
                .map(|(p, l)| format!("{p}: {l}"))
                .collect::<Vec<_>>()
                .join("; ");
            let _ = writeln!(
                s,
                "| {} | `{}` | {} {} | **{}** | {} | {}, {}, {} | {} | {} |",
                c.paper,
                c.metric,
                c.comparison,
                c.expect,
                c.label,
                counts_text(c.level_counts),
                signed(c.effect.0),
                signed(c.effect.1),
                signed(c.effect.2),
                by_push,
                notes
            );
        }
        s += "\n";
    }
    s
}

/// Per claim, each level's pooled effect with its interval and verdict, and its seeds' cells
/// (long: `verdicts.md` carries it, the README the summary).
pub fn detail_markdown(rows: &[VerdictRow], levels: &[LevelRow]) -> String {
    let mut s = String::new();
    for c in summarise(rows, levels) {
        let of: Vec<&VerdictRow> = rows
            .iter()
            .filter(|r| r.experiment == c.experiment && r.claim == c.claim)
            .collect();
        let _ = writeln!(
            s,
            "**{}, claim {}**: {} (`{}`, {} {}): **{}**\n",
            c.experiment,
            c.claim + 1,
            c.paper,
            c.metric,
            c.comparison,
            c.expect,
            c.label
        );
        s += "| level | pooled: effect [95 % CI] subjects |";
        for seed in &c.seeds {
            let _ = write!(s, " seed {seed} |");
        }
        s += "\n| --- | --- |";
        s += &" --- |".repeat(c.seeds.len());
        s += "\n";
        for l in levels
            .iter()
            .filter(|l| l.experiment == c.experiment && l.claim == c.claim)
        {
            let _ = write!(
                s,
                "| {} | {} [{}, {}] {} **{}** |",
                level_name(l),
                signed(l.effect),
                signed(l.ci_lo),
                signed(l.ci_hi),
                l.subjects,
                letter(l.verdict)
            );
            for seed in &c.seeds {
                let cell = of
                    .iter()
                    .find(|r| r.at(&l.sweep, &l.level) && r.seed == *seed);
                match cell {
                    Some(r) => {
                        let p = if r.p.is_nan() {
                            String::new()
                        } else {
                            format!(" p {:.3}", r.p)
                        };
                        let _ = write!(
                            s,
                            " {} [{}, {}]{p} {} |",
                            signed(r.effect),
                            signed(r.ci_lo),
                            signed(r.ci_hi),
                            letter(r.verdict)
                        );
                    }
                    None => s += " |",
                }
            }
            s += "\n";
        }
        s += "\n";
    }
    s
}

/// How to read the per-level tables.
pub const DETAIL_KEY: &str = "Each level: the effect of its seeds' subjects pooled [95 % CI, subjects resampled within their seed], the subjects, and its verdict by the interval; each seed's cell: the effect [95 % CI] p and the cell's own verdict. S(upported), C(ontradicted), I(nconclusive), U(nderpowered: fewer than 8 subjects in a cell).";

/// What [`write()`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The verdict rows.
    pub rows: Vec<VerdictRow>,
    /// The pooled levels.
    pub levels: Vec<LevelRow>,
    /// The summary tables (also at the top of `verdicts.md`).
    pub markdown: String,
    /// Cells left out (with `partial`) because they do not match their manifests.
    pub left_out: Vec<String>,
}

impl Written {
    /// The verdicts written into `out` as text: the summary tables, the count, the cells left
    /// out.
    pub fn text(&self, out: &Path) -> String {
        let mut text = format!(
            "{}verdicts: {} claim judgements on cells and {} on levels in {} (verdicts.csv, levels.csv, verdicts.md)",
            self.markdown,
            self.rows.len(),
            self.levels.len(),
            out.display()
        );
        if !self.left_out.is_empty() {
            text += &format!(
                "\nleft out {} cells that do not match their manifests (never judged):\n{}",
                self.left_out.len(),
                self.left_out.join("\n")
            );
        }
        text
    }
}

/// What a verdicts folder's manifest records.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct VerdictsDetails {
    /// The sweep folders judged.
    pub sweeps: Vec<String>,
    /// Significance level of each cell's test.
    pub alpha: f64,
    /// The commit the cells were run by.
    pub cells_commit: String,
    /// Rows of `verdicts.csv`.
    pub rows: usize,
    /// Cells left out (with `--partial`) that did not match their manifests.
    pub broken_left_out: Vec<String>,
    /// The files with their rows.
    pub files: Vec<FileRows>,
}

impl ivf_results::manifest::Details for VerdictsDetails {
    const SCHEMA: &'static str = "ivf-sweep-verdicts/2";
}

/// Judge the sweeps in `dirs` and write `verdicts.csv` and `verdicts.md` into `out`, whole (an
/// earlier verdicts output of ours there is replaced only with `force`).
pub fn write(
    dirs: &[PathBuf],
    out: &Path,
    alpha: f64,
    partial: bool,
    force: bool,
) -> Result<Written> {
    let mut left_out = Vec::new();
    let rows = judge(dirs, alpha, partial, &mut left_out)?;
    if rows.is_empty() {
        return Err(Error::input(
            "no claim could be judged: the sweeps have no complete cell with usable trials",
        ));
    }
    let mut options = OutputOptions::new(VERDICTS_KIND, force);
    for d in dirs {
        options = options.protecting(&d.join(cell::CELLS));
    }
    let target = OutputDir::create(out, &options)?;
    target.write_with("verdicts.csv", |p| ivf_results::output::write_csv(p, &rows))?;
    let at = levels(&rows);
    target.write_with("levels.csv", |p| ivf_results::output::write_csv(p, &at))?;
    let md = markdown(&rows, &at, alpha);
    target.write(
        "verdicts.md",
        format!(
            "# Verdicts\n\n{md}## Per level and seed\n\n{DETAIL_KEY}\n\n{}",
            detail_markdown(&rows, &at)
        ),
    )?;
    target.finish_with(&VerdictsDetails {
        sweeps: dirs.iter().map(|d| d.display().to_string()).collect(),
        alpha,
        cells_commit: rows[0].commit.clone(),
        rows: rows.len(),
        broken_left_out: left_out.clone(),
        files: vec![
            FileRows::new("verdicts.csv", rows.len()),
            FileRows::new("levels.csv", at.len()),
            FileRows {
                file: "verdicts.md".into(),
                rows: None,
            },
        ],
    })?;
    Ok(Written {
        rows,
        levels: at,
        markdown: md,
        left_out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cell of claim `claim` ("S-VF takes longer") at `level` and `seed` whose ten subjects'
    /// differences are `effect` plus a spread of 0.1; its own verdict is `verdict`.
    fn row(level: &str, seed: u64, claim: usize, verdict: Verdict, effect: f64) -> VerdictRow {
        spread_row(level, seed, claim, verdict, effect, 0.01)
    }

    /// [`row`] with the subjects' differences `effect + spread (k - 4.5)`, k = 0..9.
    fn spread_row(
        level: &str,
        seed: u64,
        claim: usize,
        verdict: Verdict,
        effect: f64,
        spread: f64,
    ) -> VerdictRow {
        use ivf_results::claim::pool::SubjectShare;
        let spec = Claim {
            paper: format!("claim {claim}"),
            metric: "time_s".into(),
            scheme: ivf_control::Scheme::Svf,
            against: Some(ivf_control::Scheme::Ivf),
            expect: ivf_results::claim::Expect::Higher,
            margin: None,
            range: None,
            ratio: None,
            tolerance: None,
            outside_model: None,
        };
        let data = ClaimData {
            subjects: (0..10)
                .map(|k| SubjectShare {
                    diffs: vec![effect + spread * (k as f64 - 4.5) + 0.001 * seed as f64],
                    values: vec![20.0 + effect],
                    against: vec![20.0],
                })
                .collect(),
            censored: 0,
            ties: 0,
        };
        VerdictRow {
            experiment: "exp1".into(),
            sweep: "exp1-patience".into(),
            level: level.into(),
            seed,
            cell: format!("c{seed}{level}"),
            push: "distance".into(),
            commit: "abc".into(),
            claim,
            paper: format!("claim {claim}"),
            metric: "time_s".into(),
            comparison: "svf - ivf".into(),
            expect: "> 0".into(),
            subjects: 10,
            n: 30,
            censored: 0,
            ties: 0,
            effect,
            ci_lo: effect - 0.5,
            ci_hi: effect + 0.5,
            p: 0.002,
            margin: f64::NAN,
            verdict,
            also_at: String::new(),
            also: Vec::new(),
            spec,
            data,
        }
    }

    #[test]
    fn levels_pool_their_seeds_and_the_label_says_where_a_claim_fails() {
        use Verdict::*;
        let mut rows = Vec::new();
        for seed in 1..=5 {
            // Claim 0 holds at both levels; claim 1 flips sign at p = 60 and, at p = 30, has
            // an effect no interval can tell from zero.
            for level in ["p = 1", "p = 30"] {
                rows.push(row(level, seed, 0, Supported, 1.0 + seed as f64));
            }
            rows.push(row("p = 1", seed, 1, Supported, 1.0));
            rows.push(spread_row("p = 30", seed, 1, Inconclusive, 0.0, 1.0));
            rows.push(row("p = 60", seed, 1, Contradicted, -2.0));
        }
        let at = levels(&rows);
        assert_eq!(at.len(), 5);
        let l = &at[0];
        assert_eq!((l.cells, l.subjects, l.fewest), (5, 50, 10));
        assert_eq!(l.seeds, "1 2 3 4 5");
        assert_eq!(l.verdict, Supported);
        let v: Vec<Verdict> = at[2..].iter().map(|l| l.verdict).collect();
        assert_eq!(v, vec![Supported, Inconclusive, Contradicted]);
        let s = summarise(&rows, &at);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].label, Label::Supported);
        assert_eq!(s[0].counts, [10, 0, 0, 0]);
        assert_eq!(s[0].level_counts, [2, 0, 0, 0]);
        assert_eq!(s[0].seeds, vec![1, 2, 3, 4, 5]);
        assert!(s[0].notes.is_empty());
        assert_eq!(s[1].label, Label::DependsOn(vec!["p".into()]));
        assert_eq!(s[1].counts, [5, 5, 5, 0]);
        assert_eq!(
            s[1].notes,
            vec![
                "contradicted at 1 of 3 levels: p = 60".to_string(),
                "inconclusive at 1 of 3 levels: p = 30".to_string()
            ]
        );
        assert_eq!(
            s[1].by_push,
            vec![("distance".to_string(), s[1].label.clone())]
        );
        let md = markdown(&rows, &at, 0.05);
        assert!(
            md.contains("| claim 1 | `time_s` | svf - ivf > 0 | **depends on p** | 1 supported, 1 contradicted, 1 inconclusive |"),
            "{md}"
        );
        let detail = detail_markdown(&rows, &at);
        assert!(
            detail.contains("| p = 60 | -1.997 [-2.011, -1.983] 50 **C** |"),
            "{detail}"
        );
        assert!(
            detail.contains("-2.000 [-2.500, -1.500] p 0.002 C |"),
            "{detail}"
        );
    }

    #[test]
    fn grip_offsets_are_shown_by_their_means() {
        assert_eq!(
            short_level("[{ mean = 0.0, sd = 0.01 }, { mean = 0.0, sd = 0.01 }, { mean = -0.08, sd = 0.015 }]"),
            "means [0.0, 0.0, -0.08]"
        );
        assert_eq!(short_level("1.5"), "1.5");
        assert_eq!(
            short_key("operator.gentle_force.mean = 0.4; beta.k = 0.2"),
            "gentle_force.mean = 0.4; k = 0.2"
        );
        assert_eq!(short_key("x = 1.5"), "x = 1.5");
    }

    #[test]
    fn a_cell_two_sweeps_share_is_judged_and_counted_once() {
        use crate::sweep::fixture::{planned, SMALL};
        // beta.k 0.2 is exp2's default, as gentle_force.mean 0.8 is: the sweeps share a cell.
        let a = planned(SMALL);
        let other = SMALL.replace(
            "beta.k = [0.0, 0.2]",
            "\"operator.gentle_force.mean\" = [0.8, 1.4]",
        );
        let b = planned(&other);
        for p in [&a, &b] {
            for k in 0..p.plan.cells.len() {
                cell::run(&p.dir, &p.plan, k, "0/1").unwrap();
            }
        }
        let mut left = Vec::new();
        let rows = judge(&[a.dir.clone(), b.dir.clone()], 0.05, false, &mut left).unwrap();
        let claims = rows.iter().map(|r| r.claim).max().unwrap() + 1;
        // Four cells planned, three distinct.
        assert_eq!(rows.len(), 3 * claims);
        let shared: Vec<&VerdictRow> = rows.iter().filter(|r| !r.also.is_empty()).collect();
        assert_eq!(shared.len(), claims);
        for r in &shared {
            assert_eq!(r.level, "beta.k = 0.2");
            assert!(r.at("small", "beta.k = 0.2"));
            assert!(
                r.also_at.contains("operator.gentle_force.mean = 0.8"),
                "{}",
                r.also_at
            );
            assert_eq!(r.places().count(), 2);
        }
        // The summary counts distinct cells; the shared one is at both its levels.
        let at = levels(&rows);
        let s = summarise(&rows, &at);
        assert_eq!(s[0].counts.iter().sum::<usize>(), 3);
        assert_eq!(s[0].level_counts.iter().sum::<usize>(), 4);
        let md = detail_markdown(&rows, &at);
        assert!(
            md.contains("| k = 0.2 |") && md.contains("| gentle_force.mean = 0.8 |"),
            "{md}"
        );
    }
}
