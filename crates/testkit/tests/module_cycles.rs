//! No two modules of any crate import each other, directly or round a longer cycle.

use ivf_testkit::modules::{cycles, graph};
use std::path::Path;

#[test]
fn no_crate_has_an_import_cycle() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    let mut found = Vec::new();
    let bench = crates.join("../bench");
    let dirs = std::fs::read_dir(&crates)
        .unwrap()
        .map(|e| e.unwrap().path())
        .chain(std::iter::once(bench));
    for d in dirs {
        let src = d.join("src");
        if !src.is_dir() {
            continue;
        }
        let g = graph(&src);
        checked += g.len();
        for c in cycles(&g) {
            found.push(format!("{}: {c}", src.display()));
        }
    }
    assert!(
        checked > 100,
        "only {checked} modules found under {}",
        crates.display()
    );
    assert!(found.is_empty(), "import cycles:\n{}", found.join("\n"));
}
