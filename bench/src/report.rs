//! A table of criterion medians, printed after a benchmark run so that a reader takes the
//! figures in at a glance (criterion itself prints each benchmark's interval on its own).

use std::path::PathBuf;

/// Criterion's output folder: `$CARGO_TARGET_DIR/criterion` or the workspace's `target/criterion`.
pub fn criterion_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"))
        .join("criterion")
}

/// Median (ns) of one benchmark's last run, from criterion's `estimates.json`.
pub fn median_ns(group: &str, bench: &str) -> Option<f64> {
    let dir = criterion_dir()
        .join(group)
        .join(sanitize(bench))
        .join("new/estimates.json");
    let text = std::fs::read_to_string(dir).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// Criterion's folder name for a benchmark id.
fn sanitize(id: &str) -> String {
    id.chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | ':' | '*' | '?' | '"' | '<' | '>' | '|') {
                '_'
            } else {
                c
            }
        })
        .collect()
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

/// Print `group`'s benchmarks (in `order`) with their medians, and each one's ratio to `base`.
pub fn print_table(group: &str, order: &[String], base: Option<&str>) {
    let base_ns = base.and_then(|b| median_ns(group, b));
    println!("\n{group}: medians of this run");
    println!(
        "{:<58} {:>12} {:>10}",
        "benchmark",
        "median",
        base.map_or("", |_| "x base")
    );
    for b in order {
        match median_ns(group, b) {
            Some(ns) => {
                let ratio = base_ns.map_or(String::new(), |bn| format!("{:.2}", ns / bn));
                println!("{:<58} {:>12} {:>10}", b, human(ns), ratio);
            }
            None => println!("{:<58} {:>12}", b, "(not run)"),
        }
    }
}

static RAN: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Note that benchmark `id` ran in this process (call it inside the `bench_function` closure,
/// which criterion only calls for benchmarks its filter selects).
pub fn record(id: &str) {
    let mut ran = RAN.lock().unwrap_or_else(|e| e.into_inner());
    if !ran.iter().any(|r| r == id) {
        ran.push(id.to_string());
    }
}

/// [`print_table`] for the benchmarks recorded in this process, in the order they ran.
pub fn print_recorded(group: &str, base: Option<&str>) {
    let ran = RAN.lock().unwrap_or_else(|e| e.into_inner()).clone();
    print_table(group, &ran, base);
}
