//! `ivf latency`: time every control step of a deterministic workload, per back-end and option,
//! into an HdrHistogram; print the percentiles, write `latency.csv` and one `.hgrm` per row.

use crate::input::check_count;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ivf_control::BackendKind;
use ivf_guidance::{GradientMethod, GuidanceParams, HessianMethod, Target};
use ivf_harness::output::{write_csv, OutputDir, OutputOptions};
use ivf_harness::provenance::{machine, COMMIT};
use ivf_harness::Error;
use ivf_ik::{Hessian, IkSettings};
use ivf_kinematics::{kuka_lbr_med7_r800, Q7};
use ivf_sim::latency::{
    measure, new_histogram, percentile_distribution, LatencyConfig, Run, Workload,
};
use nalgebra::Vector3;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Most timed steps per row (a histogram takes them all; the bound keeps a typo from running for
/// days).
const MAX_STEPS: u64 = 100_000_000;

/// Arguments of `ivf latency`.
#[derive(Args, Debug)]
pub struct LatencyArgs {
    /// IK back-ends (repeat the option for several).
    #[arg(long = "backend", value_enum, default_values_t = [BackendKind::QpGoldfarbIdnani])]
    pub backends: Vec<BackendKind>,
    /// Gradients of beta (repeatable).
    #[arg(long = "gradient", value_enum, default_values_t = [GradientMethod::Analytic])]
    pub gradients: Vec<GradientMethod>,
    /// Hessian off/on (repeatable; the classical back-end has none and runs once).
    #[arg(long = "hessian", value_enum, default_values_t = [Hessian::Off])]
    pub hessians: Vec<Hessian>,
    /// How the Hessian is computed in the rows with it on.
    #[arg(long, value_enum, default_value_t = HessianMethod::Analytic)]
    pub hessian_method: HessianMethod,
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

fn workload(spec: &str) -> Result<Workload, Error> {
    let robot = kuka_lbr_med7_r800();
    match spec {
        "closed-loop" => Workload::closed_loop(&robot).map_err(Error::input),
        "random" => {
            let states = ivf_testkit::random_states(1, 1000, &robot, &GuidanceParams::default());
            Ok(Workload::from_runs(
                "random",
                states.into_iter().map(|s| Run {
                    start: s.start,
                    target: s.target,
                    states: vec![(s.q, s.force, s.torque)],
                }),
            ))
        }
        path => problem_workload(Path::new(path)),
    }
}

/// The states of exported problems: a folder of `ivf-qp/1` JSON files, or one file.
fn problem_workload(path: &Path) -> Result<Workload, Error> {
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| Error::input(format!("--workload {}: {e}", path.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        v.sort();
        v
    } else if path.is_file() {
        vec![path.to_path_buf()]
    } else {
        return Err(Error::input(format!(
            "--workload {:?}: expected closed-loop, random, or an exported problem folder or file",
            path.display().to_string()
        )));
    };
    let mut runs = Vec::with_capacity(files.len());
    for f in &files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| Error::input(format!("--workload {}: {e}", f.display())))?;
        let doc: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("--workload {}: not JSON: {e}", f.display())))?;
        // A folder holds problems beside other JSON (the exporter's manifest): read problems only.
        if doc.get("schema").and_then(|s| s.as_str()) != Some("ivf-qp/1") {
            if path.is_dir() {
                continue;
            }
            return Err(Error::input(format!(
                "--workload {}: not an exported problem (no \"schema\": \"ivf-qp/1\")",
                f.display()
            )));
        }
        let m = &doc["metadata"];
        let vec = |field: &str, v: &serde_json::Value| -> Result<Vec<f64>, Error> {
            v.as_array()
                .and_then(|a| a.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>())
                .ok_or_else(|| {
                    Error::input(format!(
                        "--workload {}: metadata.{field} is missing or not a list of numbers",
                        f.display()
                    ))
                })
        };
        let q = vec("q", &m["q"])?;
        let v3 = |field: &str, v: &serde_json::Value| -> Result<Vector3<f64>, Error> {
            let x = vec(field, v)?;
            (x.len() == 3)
                .then(|| Vector3::new(x[0], x[1], x[2]))
                .ok_or_else(|| {
                    Error::input(format!(
                        "--workload {}: metadata.{field} has {} numbers, expected 3",
                        f.display(),
                        x.len()
                    ))
                })
        };
        if q.len() != 7 {
            return Err(Error::input(format!(
                "--workload {}: metadata.q has {} numbers, expected 7",
                f.display(),
                q.len()
            )));
        }
        runs.push(Run {
            start: v3("start", &m["start"])?,
            target: Target::from_rotation_vector(
                v3("target.position", &m["target"]["position"])?,
                v3("target.rotation_vector", &m["target"]["rotation_vector"])?,
            ),
            states: vec![(
                Q7::from_column_slice(&q),
                v3("force", &m["force"])?,
                v3("torque", &m["torque"])?,
            )],
        });
    }
    if runs.is_empty() {
        return Err(Error::input(format!(
            "--workload {}: no problem files (.json of schema ivf-qp/1)",
            path.display()
        )));
    }
    Ok(Workload::from_runs(&path.display().to_string(), runs))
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
    // Read before pinning: pinning narrows what the thread sees as available cores.
    let machine = machine();
    let pinned = pin(args.pin)?;
    let w = workload(&args.workload)?;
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
        let ik = IkSettings {
            gradient: g,
            hessian: h,
            hessian_method: args.hessian_method,
            ..Default::default()
        };
        let base = k as u64 * args.steps;
        let mut row = measure(&robot, &params, &w, b, &ik, &cfg, &mut hist, &|n| {
            bar.set_position(base + n)
        })?;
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
    out.finish_with(json!({
        "workload": w.name,
        "steps": args.steps,
        "warmup": args.warmup,
        "budget_us": args.budget_us,
        "pinned": pinned,
    }))?;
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
