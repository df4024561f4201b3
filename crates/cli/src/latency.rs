//! `ivf latency`: time every control step of a deterministic workload, per back-end and option,
//! into an HdrHistogram; print the percentiles, write `latency.csv` and one `.hgrm` per row.

use crate::input::check_count;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::Backend;
use ivf_control::ControlSettings;
use ivf_guidance::{GradientMethod, GuidanceParams};
use ivf_harness::latency::{
    measure, new_histogram, percentile_distribution, LatencyConfig, Variant, Workload,
};
use ivf_harness::output::{write_csv, OutputDir, OutputOptions};
use ivf_harness::provenance::COMMIT;
use ivf_harness::Error;
use ivf_ik::Hessian;
use ivf_kinematics::kuka_lbr_med7_r800;
use serde_json::json;
use std::path::PathBuf;

/// Most timed steps per row (a histogram takes them all; the bound keeps a typo from running for
/// days).
const MAX_STEPS: u64 = 100_000_000;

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

fn pin(core: Option<usize>) -> Result<String, Error> {
    let Some(core) = core else {
        return Ok("no".into());
    };
    let ids = core_affinity::get_core_ids().unwrap_or_default();
    let Some(id) = ids.iter().find(|c| c.id == core) else {
        let have: Vec<String> = ids.iter().map(|c| c.id.to_string()).collect();
        return Err(Error::input(format!(
            "--pin {core}: no such core (this machine has {})",
            if have.is_empty() {
                "none that the OS reports".to_string()
            } else {
                have.join(", ")
            }
        )));
    };
    Ok(if core_affinity::set_for_current(*id) {
        format!("core {core}")
    } else {
        eprintln!("note: the OS refused to pin the thread to core {core}; measuring unpinned");
        "refused".into()
    })
}

/// Run `ivf latency`.
pub fn run(args: &LatencyArgs) -> Result<String, Error> {
    check_count("steps", args.steps, 1, MAX_STEPS)?;
    check_count("warmup", args.warmup, 0, MAX_STEPS)?;
    if !(args.budget_us.is_finite() && args.budget_us > 0.0) {
        return Err(Error::input(format!(
            "--budget-us {}: expected a time > 0 (us)",
            args.budget_us
        )));
    }
    for &b in &args.backends {
        crate::input::require_available(b)?;
    }
    let out = OutputDir::create(&args.out, &OutputOptions::new("latency", args.force))?;
    // Read before pinning: pinning narrows what the thread sees as available cores. The rows
    // and the manifest name the same machine.
    let provenance = ivf_harness::output::Provenance::of_this_process();
    let machine = provenance.machine.clone();
    let pinned = pin(args.pin)?;
    let w = Workload::parse(&args.workload)?;
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let cfg = LatencyConfig {
        steps: args.steps,
        warmup: args.warmup,
        budget_us: args.budget_us,
    };
    let mut variants = Vec::new();
    for &b in &args.backends {
        for &g in &args.gradients {
            let hessians: &[Hessian] = if b.is_qp() {
                &args.hessians
            } else {
                &[Hessian::Off]
            };
            for &h in hessians {
                if variants.contains(&(b, g, h)) {
                    return Err(Error::input(format!(
                        "--backend {b} --gradient {g} --hessian {h}: given twice; each row is measured once"
                    )));
                }
                variants.push((b, g, h));
            }
        }
    }
    let bar = ProgressBar::new(args.steps * variants.len() as u64);
    if args.steps * (variants.len() as u64) < 500_000 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps, eta {eta}")
            .expect("valid template"),
    );
    let mut rows = Vec::new();
    let mut hist = new_histogram();
    for (k, &(b, g, h)) in variants.iter().enumerate() {
        let mut settings = ControlSettings::default();
        settings.beta.gradient = g;
        settings.ik.hessian = h;
        let variant = Variant {
            backend: b,
            settings,
        };
        let base = k as u64 * args.steps;
        let mut row = measure(&robot, &params, &w, &variant, &cfg, &mut hist, &|n| {
            bar.set_position(base + n)
        })?;
        if row.steps == 0 {
            return Err(Error::Failed {
                what: format!(
                    "--backend {b} --gradient {g} --hessian {h}: the controller refused all {} steps of workload {} (inputs out of its contract); no latency to report, nothing written",
                    row.refused_steps, w.name
                ),
            });
        }
        row.pinned = pinned.clone();
        row.commit = COMMIT.into();
        row.machine = machine.clone();
        out.write(
            &format!("{b}_{g}_hessian-{h}.hgrm"),
            percentile_distribution(&hist),
        )?;
        rows.push(row);
    }
    bar.finish_and_clear();
    out.write_with("latency.csv", |p| write_csv(p, &rows))?;
    out.finish(
        &provenance,
        json!({
            "workload": w.name,
            "steps": args.steps,
            "warmup": args.warmup,
            "budget_us": args.budget_us,
            "pinned": pinned,
        }),
    )?;
    if args.json {
        let v: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "backend": r.backend, "gradient": r.gradient, "hessian": r.hessian,
                    "steps": r.steps, "mean_us": r.mean_us, "p50_us": r.p50_us,
                    "p90_us": r.p90_us, "p99_us": r.p99_us, "p999_us": r.p999_us,
                    "p9999_us": r.p9999_us, "max_us": r.max_us,
                    "over_budget": r.over_budget, "over_10us": r.over_10us,
                })
            })
            .collect();
        return Ok(serde_json::Value::Array(v).to_string());
    }
    let mut t = format!(
        "workload {} ({} steps a pass), {} timed steps after {} warm-up per row; clock pair {:.0} ns (included); pinned: {pinned}; {machine}; commit {COMMIT}\n",
        w.name,
        w.len(),
        args.steps,
        args.warmup,
        rows.first().map_or(f64::NAN, |r| r.clock_overhead_ns)
    );
    t += &format!(
        "{:<38} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8}\n",
        "backend / gradient / hessian",
        "mean",
        "p50",
        "p90",
        "p99",
        "p99.9",
        "p99.99",
        "max",
        ">budget",
        ">10us"
    );
    for r in &rows {
        t += &format!(
            "{:<38} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>9.3} {:>9.1} {:>8} {:>8}\n",
            format!("{} / {} / {}", r.backend, r.gradient, r.hessian),
            r.mean_us,
            r.p50_us,
            r.p90_us,
            r.p99_us,
            r.p999_us,
            r.p9999_us,
            r.max_us,
            r.over_budget,
            r.over_10us
        );
    }
    t += &format!("(us) written to {}", args.out.display());
    Ok(t)
}
