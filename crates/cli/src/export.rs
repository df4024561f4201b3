//! `ivf export-problems`: the problem exporter ([`ivf_harness::export`]) from the command line.

use clap::Args;
use ivf_harness::export::{self, ExportConfig, Family};
use ivf_results::Error;
use std::path::PathBuf;

/// Arguments of `ivf export-problems`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Number of problems.
    #[arg(long, default_value_t = 300)]
    pub count: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (refused when not empty, unless --force).
    #[arg(long, default_value = "problems/ivf_reference")]
    pub out: PathBuf,
    /// Replace an earlier export in --out (only the files its manifest lists are deleted; the
    /// new set appears whole, or not at all).
    #[arg(long)]
    pub force: bool,
    /// Also export this many states sampled along closed-loop runs (exp1 and exp2, every
    /// scheme's first subject, qp-goldfarb-idnani), evenly spaced in time (family `mixed` only).
    #[arg(long, default_value_t = 0)]
    pub closed_loop: usize,
    /// Which problems: `mixed` (the reference set: every state kind and option combination in
    /// turn) or one family that stresses one thing: closed-loop, near-boundary, near-target,
    /// near-singular, joint-limits, hessian-on, numeric-gradient (see problems/README.md).
    #[arg(long, default_value = "mixed")]
    pub family: String,
}

/// Run `ivf export-problems`.
pub fn run(args: &ExportArgs) -> Result<String, Error> {
    export::run(&ExportConfig {
        count: args.count,
        seed: args.seed,
        out: args.out.clone(),
        force: args.force,
        closed_loop: args.closed_loop,
        family: Family::parse(&args.family)?,
    })
}
