//! `ivf report`: the figures and `report.html` ([`ivf_figures`]) of what the other commands wrote.

use clap::Args;
use ivf_figures::{collect, write, Format};
use ivf_results::output::{OutputDir, OutputOptions};
use ivf_results::Error;
use std::path::PathBuf;

/// Arguments of `ivf report`.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Folder the other commands wrote into.
    #[arg(long, default_value = "results")]
    pub from: PathBuf,
    /// Output folder (written whole; an existing one is replaced only with --force, and only if it
    /// is an earlier report).
    #[arg(long, default_value = "results/figures")]
    pub out: PathBuf,
    /// Figure format: svg, or png (rasterised with resvg; builds with the `png` feature).
    #[arg(long, default_value = "svg")]
    pub format: String,
    /// Experiment drawn as Fig. 7 (box plots).
    #[arg(long, default_value = "exp1")]
    pub exp1: String,
    /// Experiment drawn as Fig. 8 and 9 (paths, beta).
    #[arg(long, default_value = "exp2")]
    pub exp2: String,
    /// Replace an earlier report in `--out` (only the files its manifest lists are deleted).
    #[arg(long)]
    pub force: bool,
}

/// Run `ivf report`.
pub fn run(args: &ReportArgs) -> Result<String, Error> {
    let format = Format::parse(&args.format)?;
    let c = collect(&args.from, &args.exp1, &args.exp2)?;
    let dir = OutputDir::create(
        &args.out,
        &OutputOptions::new("report", args.force).protecting(&args.from),
    )?;
    let (files, warnings) = write(&c, &args.from, &args.out, format, dir)?;
    let mut s = String::new();
    for f in &files {
        s += &format!("wrote {}\n", args.out.join(f).display());
    }
    for (f, why) in &c.skipped {
        s += &format!("skipped {f}: {why}\n");
    }
    for w in warnings {
        s += &format!("warning: {w}\n");
    }
    s.pop();
    Ok(s)
}
