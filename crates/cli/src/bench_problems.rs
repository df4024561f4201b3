//! `ivf bench-problems`: the Rust solvers' comparison ([`ivf_harness::bench_problems`]) from the
//! command line.

use clap::Args;
use ivf_harness::bench_problems::{self, BenchConfig, SettingsLevel};
use ivf_qp::SolverKind;
use ivf_results::Error;
use std::path::PathBuf;

/// Arguments of `ivf bench-problems`.
#[derive(Args, Debug)]
pub struct BenchProblemsArgs {
    /// Folders of exported problems (`*.json`, schema ivf-qp/1); warm starts run within a folder.
    #[arg(required = true, num_args = 1..)]
    pub dir: Vec<PathBuf>,
    /// Solvers, comma-separated: goldfarb-idnani (ours; `dense` is accepted), clarabel, osqp.
    #[arg(long, value_delimiter = ',', default_value = "goldfarb-idnani")]
    pub solver: Vec<String>,
    /// Accuracy levels, comma-separated: default, high_accuracy, low_accuracy. The dense solver solves to rounding at every level; at
    /// `high_accuracy` it also refines `x` and the multipliers in closed form (off in the control
    /// loop, which reads only `x`).
    #[arg(long, value_delimiter = ',', default_value = "default")]
    pub settings: Vec<String>,
    /// Solves per problem and mode.
    #[arg(long, default_value_t = 30)]
    pub repeat: u64,
    /// Leave out the warm-start rows.
    #[arg(long)]
    pub cold_only: bool,
    /// Output folder: `results.csv` (qpbenchmark's columns and ours) and `manifest.json`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an earlier output of `ivf bench-problems` in `--out` (only the files its manifest
    /// lists are deleted).
    #[arg(long)]
    pub force: bool,
}

/// Run `ivf bench-problems`.
pub fn run(args: &BenchProblemsArgs) -> Result<String, Error> {
    bench_problems::run(&BenchConfig {
        dirs: args.dir.clone(),
        solvers: args
            .solver
            .iter()
            .map(|s| {
                s.parse::<SolverKind>()
                    .map_err(|e| Error::input(e.to_string()))
            })
            .collect::<Result<_, _>>()?,
        settings: args
            .settings
            .iter()
            .map(|s| SettingsLevel::parse(s))
            .collect::<Result<_, _>>()?,
        repeat: args.repeat,
        cold_only: args.cold_only,
        out: args.out.clone(),
        force: args.force,
    })
}
