//! `ivf stress`: the fault-injection harness ([`ivf_harness::stress`]) from the command line.

use clap::Args;
use ivf_control::Backend;
use ivf_harness::stress::{self, StressCounts};
use ivf_results::Error;
use serde_json::json;

/// Arguments of `ivf stress`.
#[derive(Args, Debug)]
pub struct StressArgs {
    /// Steps per back-end.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// Seed of the states and the faults.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// IK back-ends (repeatable).
    #[arg(long = "backend", value_parser = crate::input::backend(), default_values_t = [Backend::QP_GOLDFARB_IDNANI, Backend::CLASSICAL])]
    pub backends: Vec<Backend>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Run `ivf stress`; `Ok((text, passed))`.
pub fn run(args: &StressArgs) -> Result<(String, bool), Error> {
    for &b in &args.backends {
        ivf_results::error::require_backend(b)?;
    }
    let rows: Vec<StressCounts> = stress::run(&args.backends, args.steps, args.seed)?;
    let passed = stress::passed(&rows);
    if args.json {
        return Ok((json!(rows).to_string(), passed));
    }
    let mut t = format!(
        "ivf stress: {} steps per back-end, seed {}\n",
        args.steps, args.seed
    );
    for r in &rows {
        t += &format!(
            "{}: refused {} (fixtures {}), injected solver faults {}, failures {} (held {}), max cone violation {:.3} mm\n",
            r.backend, r.refused, r.refused_fixtures, r.injected_solver_faults, r.solver_failures,
            r.held_after_failure, r.max_cone_violation_mm
        );
        for (name, v) in r.must_be_zero() {
            t += &format!(
                "  {name:<24} {v}{}\n",
                if v == 0 { "" } else { "  MUST BE 0" }
            );
        }
    }
    t += if passed {
        "passed"
    } else {
        "FAILED: a count that must be zero is not"
    };
    Ok((t, passed))
}
