//! What a benchmark run leaves: a table of medians on stdout, `results/bench.csv` (one tidy row
//! per benchmark that ran, with provenance) and, with criterion's `--baseline NAME`, the ratios
//! to that saved baseline (`results/bench_compare.csv`).
//!
//! Criterion's results are read through its output files: every benchmark's folder holds
//! `new/benchmark.json` (`group_id`, `function_id`, `full_id`, `directory_name`) and
//! `new/estimates.json` (`mean`, `median`, `median_abs_dev`, each with `point_estimate` and a
//! `confidence_interval`), and `new/sample.json` (`iters`, `times`); a saved baseline `B` sits
//! beside `new` as `B/`. The folder of a benchmark is found by its `full_id`, not by re-deriving
//! criterion's file-name sanitising.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::SystemTime;

/// Criterion's output folder: `$CARGO_TARGET_DIR/criterion` or the workspace's `target/criterion`.
pub fn criterion_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"))
        .join("criterion")
}

/// The workspace's `results/` folder.
pub fn results_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../results");
    std::fs::create_dir_all(&p).ok();
    p.canonicalize().unwrap_or(p)
}

/// What a benchmark measures, in the tidy columns of `bench.csv` (empty where it does not apply).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BenchMeta {
    /// IK back-end or solver.
    pub backend: String,
    /// Gradient of beta.
    pub gradient: String,
    /// Hessian off/on.
    pub hessian: String,
    /// The inputs.
    pub workload: String,
}

/// One benchmark's figures from criterion's files (ns).
#[derive(Clone, Debug, PartialEq)]
pub struct Figures {
    /// `group_id`.
    pub group: String,
    /// `function_id` (the benchmark's name in its group).
    pub benchmark: String,
    /// Median.
    pub median_ns: f64,
    /// Mean.
    pub mean_ns: f64,
    /// 95 % confidence interval of the median.
    pub ci_low_ns: f64,
    /// 95 % confidence interval of the median.
    pub ci_high_ns: f64,
    /// Median absolute deviation.
    pub mad_ns: f64,
    /// Samples.
    pub samples: usize,
    /// When `new/` was written.
    pub modified: SystemTime,
    /// The benchmark's folder.
    pub dir: PathBuf,
}

fn read_json(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// The figures of a benchmark folder's `which` estimates (`new` or a baseline's name).
fn figures(dir: &Path, which: &str) -> Option<Figures> {
    let b = read_json(&dir.join(which).join("benchmark.json"))?;
    let e = read_json(&dir.join(which).join("estimates.json"))?;
    let s = read_json(&dir.join(which).join("sample.json"));
    let num = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    Some(Figures {
        group: b["group_id"].as_str()?.to_string(),
        benchmark: b["function_id"].as_str().unwrap_or("").to_string(),
        median_ns: num(&e["median"]["point_estimate"]),
        mean_ns: num(&e["mean"]["point_estimate"]),
        ci_low_ns: num(&e["median"]["confidence_interval"]["lower_bound"]),
        ci_high_ns: num(&e["median"]["confidence_interval"]["upper_bound"]),
        mad_ns: num(&e["median_abs_dev"]["point_estimate"]),
        samples: s
            .as_ref()
            .and_then(|s| s["iters"].as_array().map(|a| a.len()))
            .unwrap_or(0),
        modified: std::fs::metadata(dir.join(which).join("estimates.json"))
            .and_then(|m| m.modified())
            .unwrap_or(SystemTime::UNIX_EPOCH),
        dir: dir.to_path_buf(),
    })
}

/// Every benchmark folder under criterion's output (those with a `new/benchmark.json`).
pub fn all_benchmarks() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![criterion_dir()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.join("new").join("benchmark.json").is_file() {
                out.push(p);
            } else if p.is_dir() && p.file_name().is_some_and(|n| n != "report") {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The figures of benchmark `bench` of `group`, found by its `full_id`.
pub fn find(group: &str, bench: &str) -> Option<Figures> {
    let full = format!("{group}/{bench}");
    all_benchmarks().into_iter().find_map(|d| {
        let b = read_json(&d.join("new").join("benchmark.json"))?;
        (b["full_id"].as_str() == Some(&full)).then(|| figures(&d, "new"))?
    })
}

/// Median (ns) of one benchmark's last run.
pub fn median_ns(group: &str, bench: &str) -> Option<f64> {
    find(group, bench).map(|f| f.median_ns)
}

fn human(ns: f64) -> String {
    if ns >= 1e6 {
        format!("{:.2} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.2} us", ns / 1e3)
    } else {
        format!("{:.1} ns", ns)
    }
}

static RAN: Mutex<Vec<(String, BenchMeta)>> = Mutex::new(Vec::new());
static STARTED: Mutex<Option<SystemTime>> = Mutex::new(None);

fn started() -> SystemTime {
    *STARTED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get_or_insert_with(SystemTime::now)
}

/// Note that benchmark `id` ran in this process, with what it measures (call it inside the
/// `bench_function` closure, which criterion only calls for benchmarks its filter selects).
pub fn record(id: &str, meta: BenchMeta) {
    started();
    let mut ran = RAN.lock().unwrap_or_else(|e| e.into_inner());
    if !ran.iter().any(|(r, _)| r == id) {
        ran.push((id.to_string(), meta));
    }
}

/// Call first in a benchmark binary's `main`: benchmarks written after this count as this run's.
pub fn start() {
    started();
}

/// The value of criterion's `--baseline NAME` on the command line, if given.
fn baseline_arg() -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == "--baseline")
        .and_then(|i| args.get(i + 1).cloned())
        .or_else(|| {
            args.iter()
                .find_map(|a| a.strip_prefix("--baseline=").map(String::from))
        })
}

fn command_output(cmd: &str, args: &[&str]) -> String {
    std::process::Command::new(cmd)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Now as UTC `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    utc(SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64)
}

/// Unix seconds as UTC `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, Howard Hinnant's algorithm).
pub fn utc(s: i64) -> String {
    let (days, rem) = (s.div_euclid(86400), s.rem_euclid(86400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

const HEADER: [&str; 16] = [
    "group",
    "benchmark",
    "backend",
    "gradient",
    "hessian",
    "workload",
    "median_ns",
    "mean_ns",
    "ci_low_ns",
    "ci_high_ns",
    "mad_ns",
    "samples",
    "commit",
    "rustc",
    "cpu",
    "date",
];

/// Replace the rows of `(group, benchmark)` keys in a CSV file by `rows` (written to a temporary
/// file, then renamed: a reader never sees half a file).
fn merge_csv(path: &Path, header: &[&str], rows: Vec<Vec<String>>) -> std::io::Result<()> {
    let mut table: BTreeMap<(String, String), Vec<String>> = BTreeMap::new();
    if let Ok(mut r) = csv::Reader::from_path(path) {
        if r.headers()
            .is_ok_and(|h| h.iter().eq(header.iter().copied()))
        {
            for rec in r.records().flatten() {
                let v: Vec<String> = rec.iter().map(String::from).collect();
                table.insert((v[0].clone(), v[1].clone()), v);
            }
        }
    }
    for v in rows {
        table.insert((v[0].clone(), v[1].clone()), v);
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension(format!("csv.partial-{}", std::process::id()));
    {
        let mut w = csv::Writer::from_path(&tmp)?;
        w.write_record(header)?;
        for v in table.values() {
            w.write_record(v)?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path)
}

/// Call last in a benchmark binary's `main`: print the medians of every benchmark of `group`
/// that ran in this process (with its ratio to `base`), write them to `results/bench.csv`, and
/// compare with criterion's `--baseline` when one was given.
pub fn finish(group: &str, base: Option<&str>) {
    let since = started();
    let recorded = RAN.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let mut ran: Vec<(Figures, BenchMeta)> = all_benchmarks()
        .iter()
        .filter_map(|d| figures(d, "new"))
        .filter(|f| f.group == group && f.modified >= since)
        .map(|f| {
            let meta = recorded
                .iter()
                .find(|(id, _)| *id == f.benchmark)
                .map(|(_, m)| m.clone())
                .unwrap_or_default();
            (f, meta)
        })
        .collect();
    // In the order they ran.
    ran.sort_by_key(|(f, _)| f.modified);
    let base_ns = base.and_then(|b| {
        ran.iter()
            .find(|(f, _)| f.benchmark == b)
            .map(|(f, _)| f.median_ns)
    });
    println!("\n{group}: medians of this run");
    println!(
        "{:<64} {:>12} {:>10}",
        "benchmark",
        "median",
        base_ns.map_or("", |_| "x base")
    );
    for (f, _) in &ran {
        let ratio = base_ns.map_or(String::new(), |b| format!("{:.2}", f.median_ns / b));
        println!(
            "{:<64} {:>12} {:>10}",
            f.benchmark,
            human(f.median_ns),
            ratio
        );
    }
    let (commit, rustc, cpu, date) = (
        command_output("git", &["rev-parse", "HEAD"]),
        command_output("rustc", &["--version"]),
        ivf_results::provenance::cpu_model(),
        utc_now(),
    );
    let rows = ran
        .iter()
        .map(|(f, m)| {
            vec![
                f.group.clone(),
                f.benchmark.clone(),
                m.backend.clone(),
                m.gradient.clone(),
                m.hessian.clone(),
                m.workload.clone(),
                format!("{:.3}", f.median_ns),
                format!("{:.3}", f.mean_ns),
                format!("{:.3}", f.ci_low_ns),
                format!("{:.3}", f.ci_high_ns),
                format!("{:.3}", f.mad_ns),
                f.samples.to_string(),
                commit.clone(),
                rustc.clone(),
                cpu.clone(),
                date.clone(),
            ]
        })
        .collect();
    let path = results_dir().join("bench.csv");
    match merge_csv(&path, &HEADER, rows) {
        Ok(()) => println!("rows: {}", path.display()),
        Err(e) => eprintln!("cannot write {}: {e}", path.display()),
    }
    if let Some(b) = baseline_arg() {
        compare(group, &b, &ran, &date);
    }
}

/// Print and write each benchmark's change against saved baseline `name`.
fn compare(group: &str, name: &str, ran: &[(Figures, BenchMeta)], date: &str) {
    println!("\n{group}: this run against baseline {name:?}");
    let mut rows = Vec::new();
    for (f, _) in ran {
        let Some(b) = figures(&f.dir, name) else {
            println!("{:<64} (not in baseline)", f.benchmark);
            continue;
        };
        let change = (f.median_ns / b.median_ns - 1.0) * 100.0;
        println!(
            "{:<64} {:>12} -> {:>12} {:>+8.1} %",
            f.benchmark,
            human(b.median_ns),
            human(f.median_ns),
            change
        );
        rows.push(vec![
            f.group.clone(),
            f.benchmark.clone(),
            name.to_string(),
            format!("{:.3}", b.median_ns),
            format!("{:.3}", f.median_ns),
            format!("{change:.2}"),
            date.to_string(),
        ]);
    }
    let path = results_dir().join("bench_compare.csv");
    let header = [
        "group",
        "benchmark",
        "baseline",
        "baseline_median_ns",
        "median_ns",
        "change_pct",
        "date",
    ];
    if let Err(e) = merge_csv(&path, &header, rows) {
        eprintln!("cannot write {}: {e}", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates_are_civil_dates() {
        // Reference values from Python's datetime.
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_797_123_661), "2026-12-13T01:01:01Z");
        assert_eq!(utc(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn merge_replaces_rows_by_key_and_keeps_the_others() {
        let dir = std::env::temp_dir().join(format!("ivf-bench-csv-{}", std::process::id()));
        let path = dir.join("b.csv");
        let row = |g: &str, b: &str, v: &str| vec![g.to_string(), b.to_string(), v.to_string()];
        let h = ["group", "benchmark", "v"];
        merge_csv(&path, &h, vec![row("a", "x", "1"), row("b", "y", "2")]).unwrap();
        merge_csv(&path, &h, vec![row("a", "x", "3")]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "group,benchmark,v\na,x,3\nb,y,2\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
