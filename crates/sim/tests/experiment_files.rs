//! Every committed experiment file loads, with its arm, and passes validation.
use ivf_sim::Experiment;

#[test]
fn every_committed_experiment_file_loads() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../experiments");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let (e, robot) = Experiment::load_with_robot(path.to_str().unwrap())
                .unwrap_or_else(|err| panic!("{}: {err}", path.display()));
            assert!(!e.schemes.is_empty() && robot.joint_names().len() == 7);
            n += 1;
        }
    }
    assert!(n >= 17, "{n} experiment files");
}
