//! What merging a sweep costs: `ivf sweep merge` of 10^3 and 10^4 cells, each cell the size of
//! a paper-size exp2 run (90 trial rows). The cells are real cell folders (written whole, with
//! manifests the merge verifies by SHA-256) holding the files of one real run, so only the
//! merge is timed, not the simulation. The folders are kept in the system's temporary folder
//! between runs. Peak memory: run `ivf sweep merge` on them under `/usr/bin/time -v` (the merge
//! streams its rows; its summary holds one factor level's values at a time).

#![allow(missing_docs)] // criterion_group! defines undocumented items.
use criterion::{criterion_group, criterion_main, Criterion};
use ivf_harness::sweep::cell::{cell_dir, CELL_FILES, CELL_KIND};
use ivf_harness::sweep::{merge, Plan, Sweep};
use ivf_results::output::{OutputDir, OutputOptions};
use std::path::{Path, PathBuf};

/// A sweep folder of `n` complete cells (n a multiple of 100: 100 levels x n/100 seeds).
fn sweep_of(n: usize) -> PathBuf {
    let root = std::env::temp_dir().join(format!("ivf-bench-sweep-{n}"));
    let dir = root.join("sweep");
    if ivf_harness::sweep::Status::of(&dir, 1).is_ok_and(|s| s.done == n) {
        return dir;
    }
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let seeds: Vec<String> = (0..n / 100).map(|s| s.to_string()).collect();
    let levels: Vec<String> = (1..=100)
        .map(|k| format!("{:.3}", k as f64 * 0.002))
        .collect();
    let text = format!(
        "base = \"exp2\"\nseeds = [{}]\n[factors]\n\"beta.k\" = [{}]\n",
        seeds.join(", "),
        levels.join(", ")
    );
    let file = root.join("bench.toml");
    std::fs::write(&file, &text).unwrap();
    let (s, _) = Sweep::load(&file).unwrap();
    let plan = Plan::new(
        &s,
        &text,
        &file.display().to_string(),
        s.cells(false).unwrap(),
    );
    plan.write(&dir).unwrap();
    // One real cell's files, for every cell.
    ivf_harness::sweep::cell::run(&dir, &plan, 0, "0/1").unwrap();
    let first = cell_dir(&dir, &plan.cells[0].id);
    let files: Vec<(&str, Vec<u8>)> = CELL_FILES
        .iter()
        .map(|f| (*f, std::fs::read(first.join(f)).unwrap()))
        .collect();
    for c in &plan.cells[1..] {
        write_cell(&cell_dir(&dir, &c.id), &files);
    }
    dir
}

fn write_cell(target: &Path, files: &[(&str, Vec<u8>)]) {
    let out = OutputDir::create(target, &OutputOptions::new(CELL_KIND, false)).unwrap();
    for (f, bytes) in files {
        out.write(f, bytes).unwrap();
    }
    out.finish_with(&ivf_results::manifest::NoDetails {})
        .unwrap();
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep merge");
    g.sample_size(10);
    for n in [1_000, 10_000] {
        let dir = sweep_of(n);
        let out = dir.join("merged");
        g.bench_function(format!("{n} cells x 90 rows"), |b| {
            b.iter(|| merge::merge(&dir, &out, false, false).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
