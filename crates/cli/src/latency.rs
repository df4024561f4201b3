//! `ivf latency`: time every control step of a deterministic workload, per back-end and option,
//! into an HdrHistogram; print the percentiles, write `latency.csv` and one `.hgrm` per row.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::Backend;
use ivf_guidance::GradientMethod;
use ivf_harness::latency_run::{self, Request};
use ivf_ik::Hessian;
use ivf_results::Error;
use std::path::PathBuf;

/// Arguments of `ivf latency`.
#[derive(Args, Debug)]
pub struct LatencyArgs {
    /// IK back-ends (repeat the option for several).
    #[arg(long = "backend", value_parser = crate::input::backend(), default_values_t = [Backend::QP_GOLDFARB_IDNANI])]
    pub backends: Vec<Backend>,
    /// Gradients of beta (repeatable).
    #[arg(long = "gradient", value_parser = crate::input::choice::<GradientMethod>(), default_values_t = [GradientMethod::Analytic])]
    pub gradients: Vec<GradientMethod>,
    /// Hessian off/on (repeatable; the classical back-end has none and runs once).
    #[arg(long = "hessian", value_parser = crate::input::choice::<Hessian>(), default_values_t = [Hessian::Off])]
    pub hessians: Vec<Hessian>,
    /// `closed-loop` (a recorded exp2 I-VF trial), `random` (1000 random states, every kind),
    /// or an exported problem folder or file (its states: `metadata` of `ivf-qp/1`).
    #[arg(long, default_value = "closed-loop")]
    pub workload: String,
    /// Timed steps per row.
    #[arg(long, default_value_t = 200_000)]
    pub steps: u64,
    /// Untimed steps before them.
    #[arg(long, default_value_t = 10_000)]
    pub warmup: u64,
    /// The control period's budget (us): steps over it are counted.
    #[arg(long, default_value_t = 1000.0)]
    pub budget_us: f64,
    /// Pin the measuring thread to this core.
    #[arg(long)]
    pub pin: Option<usize>,
    /// Output folder (`latency.csv` and the `.hgrm` files).
    #[arg(long, default_value = "results/latency")]
    pub out: PathBuf,
    /// Replace a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Print a JSON list instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Run `ivf latency`.
pub fn run(args: &LatencyArgs) -> Result<String, Error> {
    let request = Request {
        backends: args.backends.clone(),
        gradients: args.gradients.clone(),
        hessians: args.hessians.clone(),
        workload: args.workload.clone(),
        steps: args.steps,
        warmup: args.warmup,
        budget_us: args.budget_us,
        pin: args.pin,
        out: args.out.clone(),
        force: args.force,
    };
    let bar = ProgressBar::hidden();
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps, eta {eta}")
            .expect("valid template"),
    );
    let o = latency_run::run(&request, &|n, total| {
        // A bar only for runs long enough to want one.
        if total >= 500_000 && bar.is_hidden() {
            bar.set_length(total);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        bar.set_position(n)
    })?;
    bar.finish_and_clear();
    if args.json {
        return Ok(serde_json::to_string(&o.rows).expect("rows serialise"));
    }
    Ok(o.text(&request))
}
