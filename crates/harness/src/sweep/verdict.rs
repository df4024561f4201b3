//! `ivf sweep verdicts`: the paper's claims (the base experiment's `[[claims]]`) judged on every
//! cell of one or more sweeps, each cell a seed and a parameter level, at the subject level
//! ([`ivf_results::claim`]). A claim is `supported` or `contradicted` only when every cell says so,
//! otherwise `not robust`; the tables say at which levels and seeds it fails to hold.
//!
//! Output (written whole): `verdicts.csv`, one row per claim and cell, and `verdicts.md`, the
//! summary table per experiment and the effect with its CI per seed and parameter level.

use super::cell::{self, CellState, ROWS};
use super::plan::Plan;
use ivf_results::claim::Claim;
use ivf_results::claim::{evaluate, robustness, Robustness, TrialTable, Verdict};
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

/// One claim over all the cells that judged it.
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
    /// `scheme - against`, or the scheme alone.
    pub comparison: String,
    /// What the paper says of it.
    pub expect: String,
    /// Supported, contradicted, inconclusive and underpowered cells.
    pub counts: [usize; 4],
    /// The smallest, median and largest effect over the cells.
    pub effect: (f64, f64, f64),
    /// The seeds judged.
    pub seeds: Vec<u64>,
    /// Every cell supported (or contradicted), or not.
    pub robustness: Robustness,
    /// The levels (over their seeds) where most seeds say another verdict than the claim's most
    /// common one, with their counts; and at how many levels the seed decides.
    pub exceptions: Vec<String>,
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
                let o = evaluate(claim, &rows, alpha);
                out.push(VerdictRow {
                    experiment: experiment.clone(),
                    sweep: sweep.clone(),
                    level: level.clone(),
                    seed: c.seed,
                    cell: c.id.to_string(),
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

/// Each claim over its cells, in order of first appearance.
pub fn summarise(rows: &[VerdictRow]) -> Vec<ClaimSummary> {
    let mut keys: Vec<(String, usize)> = Vec::new();
    for r in rows {
        let k = (r.experiment.clone(), r.claim);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(experiment, claim)| {
            let of: Vec<&VerdictRow> = rows
                .iter()
                .filter(|r| r.experiment == experiment && r.claim == claim)
                .collect();
            let mut counts = [0; 4];
            for r in &of {
                counts[verdict_index(r.verdict)] += 1;
            }
            let common = (0..4).max_by_key(|&i| (counts[i], 4 - i)).unwrap_or(0);
            let mut effects: Vec<f64> = of.iter().map(|r| r.effect).collect();
            effects.sort_by(f64::total_cmp);
            let mid = ivf_results::stats::median_iqr(&effects).0;
            let mut seeds: Vec<u64> = of.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            // Levels (over their seeds) that do not all say the most common verdict.
            let mut levels: Vec<(String, String)> = Vec::new();
            for (sweep, level) in of.iter().flat_map(|r| r.places()) {
                let k = (sweep.to_string(), level.to_string());
                if !levels.contains(&k) {
                    levels.push(k);
                }
            }
            // A level whose seeds mostly say another verdict than the claim's most common one
            // is where it fails to hold; a level with no such majority depends on the seed.
            let mut exceptions = Vec::new();
            let mut seed_dependent = 0;
            for (sweep, level) in &levels {
                let mut c = [0; 4];
                for r in of.iter().filter(|r| r.at(sweep, level)) {
                    c[verdict_index(r.verdict)] += 1;
                }
                let n: usize = c.iter().sum();
                let top = (0..4).max_by_key(|&i| (c[i], 4 - i)).unwrap_or(0);
                if top != common && 2 * c[top] > n {
                    let at = if level.is_empty() {
                        sweep.clone()
                    } else {
                        short_key(level)
                    };
                    exceptions.push(format!("{at}: {} of {n} {}", c[top], VERDICT_NAMES[top]));
                } else if c[common] != n {
                    seed_dependent += 1;
                }
            }
            if seed_dependent > 0 {
                exceptions.push(format!(
                    "the seed decides at {seed_dependent} of {} levels",
                    levels.len()
                ));
            }
            let first = of[0];
            ClaimSummary {
                experiment,
                claim,
                paper: first.paper.clone(),
                metric: first.metric.clone(),
                comparison: first.comparison.clone(),
                expect: first.expect.clone(),
                counts,
                effect: (effects[0], mid, effects[effects.len() - 1]),
                seeds,
                robustness: robustness(of.iter().map(|r| r.verdict)),
                exceptions,
            }
        })
        .collect()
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

/// The markdown tables: per experiment the summary (one row per claim), then the effect with
/// its CI and verdict per parameter level (rows) and seed (columns).
pub fn markdown(rows: &[VerdictRow], alpha: f64) -> String {
    let summaries = summarise(rows);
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
        let _ = writeln!(
            s,
            "**{e}**: {cells} distinct cells (seeds {}; every level of every sweep, a cell two levels share counted once), alpha {alpha}, subjects as the unit.\n",
            seeds
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
        s += "| claim | metric | test | verdict | cells | effect over cells: min, median, max | where it does not hold |\n";
        s += "| --- | --- | --- | --- | --- | --- | --- |\n";
        for c in &of {
            let exceptions = if c.exceptions.is_empty() {
                "-".to_string()
            } else {
                c.exceptions.join("; ")
            };
            let _ = writeln!(
                s,
                "| {} | `{}` | {} {} | **{}** | {} | {}, {}, {} | {} |",
                c.paper,
                c.metric,
                c.comparison,
                c.expect,
                c.robustness,
                counts_text(c.counts),
                signed(c.effect.0),
                signed(c.effect.1),
                signed(c.effect.2),
                exceptions
            );
        }
        s += "\n";
    }
    s
}

/// The effect with its CI and verdict per level and seed, one table per experiment (long:
/// `verdicts.md` carries it, the README the summary).
pub fn detail_markdown(rows: &[VerdictRow]) -> String {
    let mut s = String::new();
    for c in summarise(rows) {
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
            c.robustness
        );
        s += "| level |";
        for seed in &c.seeds {
            let _ = write!(s, " seed {seed} |");
        }
        s += "\n| --- |";
        s += &" --- |".repeat(c.seeds.len());
        s += "\n";
        let mut levels: Vec<(String, String)> = Vec::new();
        for (sweep, level) in of.iter().flat_map(|r| r.places()) {
            let k = (sweep.to_string(), level.to_string());
            if !levels.contains(&k) {
                levels.push(k);
            }
        }
        for (sweep, level) in levels {
            let _ = write!(s, "| {} |", if level.is_empty() { &sweep } else { &level });
            for seed in &c.seeds {
                let cell = of.iter().find(|r| r.at(&sweep, &level) && r.seed == *seed);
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

/// What [`write()`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The verdict rows.
    pub rows: Vec<VerdictRow>,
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
            "{}verdicts: {} claim judgements in {} (verdicts.csv, verdicts.md)",
            self.markdown,
            self.rows.len(),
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
    const SCHEMA: &'static str = "ivf-sweep-verdicts/1";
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
    let md = markdown(&rows, alpha);
    target.write(
        "verdicts.md",
        format!(
            "# Verdicts\n\n{md}## Per level and seed\n\nEach cell: the effect [95 % CI] p, and S(upported), C(ontradicted), I(nconclusive) or U(nderpowered: fewer than 8 subjects).\n\n{}",
            detail_markdown(&rows)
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
            FileRows {
                file: "verdicts.md".into(),
                rows: None,
            },
        ],
    })?;
    Ok(Written {
        rows,
        markdown: md,
        left_out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(level: &str, seed: u64, claim: usize, verdict: Verdict, effect: f64) -> VerdictRow {
        VerdictRow {
            experiment: "exp1".into(),
            sweep: "exp1-patience".into(),
            level: level.into(),
            seed,
            cell: format!("c{seed}{level}"),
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
        }
    }

    #[test]
    fn a_claim_is_robust_only_when_every_cell_agrees_and_the_exceptions_say_where() {
        use Verdict::*;
        let mut rows = Vec::new();
        for seed in 1..=5 {
            for (level, v) in [("p = 1", Supported), ("p = 30", Supported)] {
                rows.push(row(level, seed, 0, v, 1.0 + seed as f64));
            }
            // Claim 1 fails at one level for two seeds, and at another for four.
            let v = if seed <= 2 { Inconclusive } else { Supported };
            let w = if seed <= 4 { Contradicted } else { Supported };
            rows.push(row("p = 1", seed, 1, Supported, 1.0));
            rows.push(row("p = 30", seed, 1, v, -1.0));
            rows.push(row("operator.p = 60", seed, 1, w, -2.0));
        }
        let s = summarise(&rows);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].robustness, Robustness::Supported);
        assert_eq!(s[0].counts, [10, 0, 0, 0]);
        assert_eq!(s[0].effect, (2.0, 4.0, 6.0));
        assert_eq!(s[0].seeds, vec![1, 2, 3, 4, 5]);
        assert!(s[0].exceptions.is_empty());
        assert_eq!(s[1].robustness, Robustness::NotRobust);
        assert_eq!(s[1].counts, [9, 4, 2, 0]);
        assert_eq!(
            s[1].exceptions,
            vec![
                "p = 60: 4 of 5 contradicted".to_string(),
                "the seed decides at 1 of 3 levels".to_string()
            ]
        );
        let md = markdown(&rows, 0.05);
        assert!(md.contains("| claim 1 | `time_s` | svf - ivf > 0 | **not robust** | 9 supported, 4 contradicted, 2 inconclusive |"), "{md}");
        let detail = detail_markdown(&rows);
        assert!(
            detail.contains("| p = 30 | -1.000 [-1.500, -0.500] p 0.002 I |"),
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
        let s = summarise(&rows);
        assert_eq!(s[0].counts.iter().sum::<usize>(), 3);
        let md = detail_markdown(&rows);
        assert!(
            md.contains("| beta.k = 0.2 |") && md.contains("| operator.gentle_force.mean = 0.8 |"),
            "{md}"
        );
    }
}
