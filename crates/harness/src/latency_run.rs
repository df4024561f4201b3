//! The latency instrument (`ivf latency`): every requested back-end x gradient x Hessian
//! variant timed on one workload by [`measure`], each row with its `.hgrm` percentile file,
//! `latency.csv` and a manifest, written whole; the measuring thread optionally pinned.

use crate::latency::{
    measure, new_histogram, percentile_distribution, LatencyConfig, LatencyRow, Variant, Workload,
};
use ivf_control::{Backend, ControlSettings};
use ivf_guidance::{GradientMethod, GuidanceParams};
use ivf_ik::Hessian;
use ivf_kinematics::kuka_lbr_med7_r800;
use ivf_results::error::check_count;
use ivf_results::output::{write_csv, OutputDir, OutputOptions, Provenance};
use ivf_results::provenance::COMMIT;
use ivf_results::{Error, Result};
use std::path::PathBuf;

/// Most timed steps per row (a histogram takes them all; the bound keeps a typo from running for
/// days).
pub const MAX_STEPS: u64 = 100_000_000;

/// What to time.
#[derive(Clone, Debug)]
pub struct Request {
    /// Back-ends.
    pub backends: Vec<Backend>,
    /// Gradients of beta.
    pub gradients: Vec<GradientMethod>,
    /// Hessian options (a back-end without a QP runs with none).
    pub hessians: Vec<Hessian>,
    /// The workload ([`Workload::parse`]).
    pub workload: String,
    /// Timed steps per row.
    pub steps: u64,
    /// Untimed steps before them.
    pub warmup: u64,
    /// The control period's budget (us).
    pub budget_us: f64,
    /// Pin the measuring thread to this core.
    pub pin: Option<usize>,
    /// Output folder.
    pub out: PathBuf,
    /// Replace an earlier output of ours.
    pub force: bool,
}

/// What a latency folder's manifest records.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LatencyDetails {
    /// The workload.
    pub workload: String,
    /// Timed steps per row.
    pub steps: u64,
    /// Warm-up steps per row.
    pub warmup: u64,
    /// The control period's budget (us).
    pub budget_us: f64,
    /// How the thread was pinned.
    pub pinned: String,
}

impl ivf_results::manifest::Details for LatencyDetails {
    const SCHEMA: &'static str = "ivf-latency/1";
}

/// What was measured.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// One row per variant, in the order asked.
    pub rows: Vec<LatencyRow>,
    /// The workload's name and its steps a pass.
    pub workload: (String, usize),
    /// How the thread was pinned (`no`, `core N`, `refused`).
    pub pinned: String,
    /// The machine the rows name.
    pub machine: String,
}

impl Outcome {
    /// The rows of `request` as a table (us): the workload and clock first, then one line a
    /// variant with its percentiles and the steps over the budget.
    pub fn text(&self, request: &Request) -> String {
        let (name, len) = &self.workload;
        let mut t = format!(
            "workload {name} ({len} steps a pass), {} timed steps after {} warm-up per row; clock pair {:.0} ns (included); pinned: {}; {}; commit {COMMIT}\n",
            request.steps,
            request.warmup,
            self.rows.first().map_or(f64::NAN, |r| r.clock_overhead_ns),
            self.pinned,
            self.machine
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
        for r in &self.rows {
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
        t += &format!("(us) written to {}", request.out.display());
        t
    }
}

fn pin(core: Option<usize>) -> Result<String> {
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

/// The variants of `r` in order; the same one twice is refused.
fn variants(r: &Request) -> Result<Vec<(Backend, GradientMethod, Hessian)>> {
    let mut out = Vec::new();
    for &b in &r.backends {
        for &g in &r.gradients {
            let hessians: &[Hessian] = if b.is_qp() {
                &r.hessians
            } else {
                &[Hessian::Off]
            };
            for &h in hessians {
                if out.contains(&(b, g, h)) {
                    return Err(Error::input(format!(
                        "--backend {b} --gradient {g} --hessian {h}: given twice; each row is measured once"
                    )));
                }
                out.push((b, g, h));
            }
        }
    }
    Ok(out)
}

/// Time every variant of `request` and write the output folder whole; `progress` gets the
/// steps timed so far and their total.
pub fn run(request: &Request, progress: &dyn Fn(u64, u64)) -> Result<Outcome> {
    check_count("steps", request.steps, 1, MAX_STEPS)?;
    check_count("warmup", request.warmup, 0, MAX_STEPS)?;
    if !(request.budget_us.is_finite() && request.budget_us > 0.0) {
        return Err(Error::input(format!(
            "--budget-us {}: expected a time > 0 (us)",
            ivf_kinematics::show(request.budget_us)
        )));
    }
    for &b in &request.backends {
        ivf_results::error::require_backend(b)?;
    }
    let variants = variants(request)?;
    let out = OutputDir::create(&request.out, &OutputOptions::new("latency", request.force))?;
    // Read before pinning: pinning narrows what the thread sees as available cores. The rows
    // and the manifest name the same machine.
    let provenance = Provenance::of_this_process();
    let machine = provenance.machine.clone();
    let pinned = pin(request.pin)?;
    let w = Workload::parse(&request.workload)?;
    let robot = kuka_lbr_med7_r800();
    let params = GuidanceParams::default();
    let cfg = LatencyConfig {
        steps: request.steps,
        warmup: request.warmup,
        budget_us: request.budget_us,
    };
    let total = request.steps * variants.len() as u64;
    let mut rows = Vec::with_capacity(variants.len());
    let mut hist = new_histogram();
    for (k, &(b, g, h)) in variants.iter().enumerate() {
        let mut settings = ControlSettings::default();
        settings.beta.gradient = g;
        settings.ik.hessian = h;
        let variant = Variant {
            backend: b,
            settings,
        };
        let base = k as u64 * request.steps;
        let mut row = measure(&robot, &params, &w, &variant, &cfg, &mut hist, &|n| {
            progress(base + n, total)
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
    out.write_with("latency.csv", |p| write_csv(p, &rows))?;
    out.finish(
        &provenance,
        &LatencyDetails {
            workload: w.name.clone(),
            steps: request.steps,
            warmup: request.warmup,
            budget_us: request.budget_us,
            pinned: pinned.clone(),
        },
    )?;
    Ok(Outcome {
        rows,
        workload: (w.name.clone(), w.len()),
        pinned,
        machine,
    })
}
