//! Every committed sweep file plans: its keys exist, its levels have their types and every cell
//! passes the experiment's checks.

use ivf_harness::sweep::Sweep;

#[test]
fn every_committed_sweep_plans() {
    let dir = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../experiments/sweeps"
    ));
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let (s, _) = Sweep::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let cells = s
                .cells(false)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(!cells.is_empty());
            n += 1;
        }
    }
    assert!(n >= 10, "found {n} sweep files");
}
