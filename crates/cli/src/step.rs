//! `ivf step` (one control step through a chosen back-end) and `ivf backends`.

use crate::input::InputError;
use crate::inspect::{mat_json, vec_text};
use crate::state::{State, StateArgs};
use clap::Args;
use ivf_guidance::{GradientMethod, GuidanceState};
use ivf_ik::{
    Backend, BackendKind, BetaRule, IkBackend, IkSettings, MuRule, StepInput, StepOutput,
};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `ivf step`.
#[derive(Args, Debug)]
pub struct StepArgs {
    #[command(flatten)]
    /// Robot state, fixture, wrench.
    pub state: StateArgs,
    #[command(flatten)]
    /// Back-end choice and options.
    pub backend: BackendArgs,
}

/// Back-end selection, shared with the commands that run the closed loop.
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// IK back-end (see `ivf backends`).
    #[arg(long, default_value = "qp-dense")]
    pub backend: String,
    /// Gradient of beta: analytic or numeric.
    #[arg(long, default_value = "analytic")]
    pub gradient: String,
    /// Hessian of beta in the QP cost: off or on.
    #[arg(long, default_value = "off")]
    pub hessian: String,
    /// Joint position and velocity limits as bounds on qdot.
    #[arg(long)]
    pub joint_limits: bool,
    /// mu rule of eq. (13): symmetric (paper) or one-sided.
    #[arg(long, default_value = "symmetric")]
    pub mu_rule: String,
    /// Beta sign rule: bang-bang (paper) or smooth.
    #[arg(long, default_value = "bang-bang")]
    pub beta_rule: String,
    /// IK settings file (TOML, fields of IkSettings); the options above override it.
    #[arg(long)]
    pub ik_settings: Option<PathBuf>,
}

fn choice<T: Copy>(opt: &str, value: &str, options: &[(&str, T)]) -> Result<T, InputError> {
    options
        .iter()
        .find(|(n, _)| *n == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
            InputError(format!(
                "--{opt} {value:?}: expected one of {}",
                names.join(", ")
            ))
        })
}

impl BackendArgs {
    /// The back-end kind and its settings.
    pub fn parse(&self) -> Result<(BackendKind, IkSettings), InputError> {
        let kind = BackendKind::from_name(&self.backend).ok_or_else(|| {
            let names: Vec<&str> = BackendKind::ALL.iter().map(|b| b.0).collect();
            InputError(format!(
                "--backend {:?}: expected one of {}",
                self.backend,
                names.join(", ")
            ))
        })?;
        let mut s = match &self.ik_settings {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .map_err(|e| InputError(format!("--ik-settings {}: {e}", p.display())))?;
                toml::from_str::<IkSettings>(&text)
                    .map_err(|e| InputError(format!("--ik-settings {}: {e}", p.display())))?
            }
            None => IkSettings::default(),
        };
        s.gradient = choice("gradient", &self.gradient, &GradientMethod::ALL)?;
        s.hessian = choice("hessian", &self.hessian, &[("off", false), ("on", true)])?;
        s.joint_limits |= self.joint_limits;
        s.mu_rule = choice(
            "mu-rule",
            &self.mu_rule,
            &[
                ("symmetric", MuRule::Symmetric),
                ("one-sided", MuRule::OneSided),
            ],
        )?;
        s.beta_rule = choice(
            "beta-rule",
            &self.beta_rule,
            &[
                ("bang-bang", BetaRule::BangBang),
                ("smooth", BetaRule::Smooth),
            ],
        )?;
        s.validate()?;
        Ok((kind, s))
    }
}

/// One step at a parsed state.
pub fn run_step(s: &State, backend: &mut Backend) -> StepOutput {
    let out = s.guidance.evaluate(
        &mut GuidanceState::default(),
        &s.kin.tcp,
        &s.force,
        &s.torque,
    );
    backend.step(&StepInput {
        q: &s.q,
        kin: &s.kin,
        guidance: &out,
        target: &s.guidance.fixture.target,
        force: &s.force,
        torque: &s.torque,
        beta_enabled: true,
    })
}

/// Run `ivf step`.
pub fn run(args: &StepArgs) -> Result<String, InputError> {
    let s = args.state.parse()?;
    let (kind, settings) = args.backend.parse()?;
    let mut backend = Backend::new(kind, &s.robot, settings)?;
    let o = run_step(&s, &mut backend);
    let d = &o.diagnostics;
    if args.state.json {
        let v = json!({
            "backend": kind.name(),
            "qdot": mat_json(&o.qdot),
            "diagnostics": {
                "beta_before_deg": d.beta_before.map(f64::to_degrees),
                "beta_term": d.beta_term.name(),
                "beta_undefined": match d.beta_term { ivf_ik::BetaTermState::Undefined(e) => Some(e.to_string()), _ => None },
                "status": d.status.name(),
                "iterations": d.iterations,
                "solve_time_us": d.solve_time.as_secs_f64() * 1e6,
                "equality_residual": d.equality_residual,
                "bound_margin": d.bound_margin,
                "mu": d.mu,
                "convexified": d.convexification.clipped,
                "min_eigenvalue": d.convexification.min_eigenvalue,
                "pinv_damping": d.damping,
                "velocity_scale": d.velocity_scale,
            },
            "qp": backend.last_problem().map(ivf_qp::io::to_json),
        });
        return Ok(v.to_string());
    }
    let mut t = format!(
        "backend: {}\nqdot (rad/s): {}\n",
        kind.name(),
        vec_text(&o.qdot)
    );
    t += &format!(
        "beta before: {}\n",
        d.beta_before
            .map_or("undefined".into(), |b| format!("{:.4} deg", b.to_degrees()))
    );
    t += &format!("beta term: {}", d.beta_term.name());
    if let ivf_ik::BetaTermState::Undefined(e) = d.beta_term {
        t += &format!(" ({e})");
    }
    t += &format!(
        "\nstatus: {}  iterations: {}  solve time: {:.2} us\n",
        d.status.name(),
        d.iterations,
        d.solve_time.as_secs_f64() * 1e6
    );
    t += &format!(
        "equality residual: {:.3e}  delta/h bound margin: {:.3e}  mu: {:.4}\n",
        d.equality_residual, d.bound_margin, d.mu
    );
    t += &format!(
        "convexified: {}  pinv damping: {:.3e}  velocity scale: {:.4}",
        d.convexification.clipped, d.damping, d.velocity_scale
    );
    Ok(t)
}

/// Run `ivf backends`.
pub fn backends() -> String {
    BackendKind::ALL
        .iter()
        .map(|(name, kind, what)| {
            format!(
                "{name:<18} {what}{}",
                if kind.available() {
                    ""
                } else {
                    " [not in this build]"
                }
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}
