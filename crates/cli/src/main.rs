//! `ivf`: the I-VF workbench command line.

mod bench_problems;
mod experiment;
mod export;
mod fk;
mod input;
mod inspect;
mod latency;
mod report;
mod state;
mod step;
mod stress;
mod sweep;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// I-VF workbench: kinematics, guidance, IK back-ends and experiments for the KUKA LBR Med 7.
#[derive(Parser, Debug)]
#[command(name = "ivf", version = ivf_results::provenance::VERSION, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// TCP position, rotation, quaternion and Jacobian at a joint configuration.
    Fk(fk::FkArgs),
    /// Guidance frame, cone, force regulation, damping, velocities and beta with its derivatives.
    Inspect(state::StateArgs),
    /// One control step through an IK back-end: qdot, diagnostics and (with --json) the QP.
    Step(step::StepArgs),
    /// List the IK back-ends.
    Backends,
    /// Export I-VF QP instances (JSON with metadata and Rust solutions, and qpsolvers .npz).
    ExportProblems(export::ExportArgs),
    /// Run an experiment (exp1, exp2, paper, or a file) with simulated operators.
    Experiment(experiment::ExperimentArgs),
    /// Time every control step of a deterministic workload: percentiles, latency.csv, .hgrm.
    Latency(latency::LatencyArgs),
    /// Drive the controller with injected faults; exit 1 if a count that must be zero is not.
    Stress(stress::StressArgs),
    /// Solve every problem of an exported set with the Rust solvers by one timing protocol;
    /// rows in qpbenchmark's results columns.
    BenchProblems(bench_problems::BenchProblemsArgs),
    /// Figures (SVG/PNG) and report.html from what the other commands wrote.
    Report(report::ReportArgs),
    /// Parameter sweeps: plan a grid of experiment runs, run it by shards (here or as a SLURM
    /// job array), follow it, merge it.
    Sweep(sweep::SweepArgs),
}

/// Print the result. A closed pipe (`ivf fk --json | head -c 10`) ends quietly, as command-line
/// tools do; any other write error (a full disk) is reported with exit code 1.
fn emit(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the output: {e}");
            ExitCode::from(1)
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version are output like any other: a failed write exits 1.
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            return emit(e.render().to_string().trim_end());
        }
        Err(e) => e.exit(),
    };
    let out = match &cli.command {
        Command::Fk(a) => fk::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Step(a) => step::run(a),
        Command::Backends => Ok(ivf_control::Backend::listing()),
        Command::ExportProblems(a) => export::run(a),
        Command::Experiment(a) => experiment::run(a),
        Command::Latency(a) => latency::run(a),
        Command::Report(a) => report::run(a),
        Command::BenchProblems(a) => bench_problems::run(a),
        Command::Sweep(a) => match sweep::run(a) {
            Ok((text, passed)) => {
                let code = emit(&text);
                return if passed { code } else { ExitCode::from(1) };
            }
            Err(e) => Err(e),
        },
        Command::Stress(a) => match stress::run(a) {
            Ok((text, passed)) => {
                let code = emit(&text);
                return if passed { code } else { ExitCode::from(1) };
            }
            Err(e) => Err(e),
        },
    };
    match out {
        Ok(text) => emit(&text),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
