//! `ivf step` (one control step through a chosen back-end) and `ivf backends`.

use crate::input::Switch;
use crate::inspect::vec_text;
use crate::state::StateArgs;
use clap::Args;
use ivf_control::ControlSettings;
use ivf_control::SvfMode;
use ivf_control::{Backend, Controller, Scheme};
use ivf_guidance::GradientMethod;
use ivf_ik::{BetaRule, Hessian, MuRule};
use ivf_results::Error;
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
    /// Guidance scheme (Sec. IV; ivf-nobeta: I-VF with its beta term off, ours).
    #[arg(long, value_parser = crate::input::choice::<Scheme>(), default_value = "ivf")]
    pub scheme: Scheme,
    /// S-VF's mode switch: translation only, or rotation (the other schemes ignore it).
    #[arg(long, value_parser = crate::input::choice::<SvfMode>(), default_value = "translate")]
    pub svf_mode: SvfMode,
}

/// Back-end selection and options. An option given here overrides `--settings`; one not
/// given leaves the file's value (or the default) alone.
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// IK back-end (see `ivf backends`).
    #[arg(long, value_parser = crate::input::backend(), default_value_t = Backend::QP_GOLDFARB_IDNANI)]
    pub backend: Backend,
    /// Gradient of beta [default: analytic].
    #[arg(long, value_parser = crate::input::choice::<GradientMethod>())]
    pub gradient: Option<GradientMethod>,
    /// Hessian of beta in the QP cost, and how it is computed [default: off].
    #[arg(long, value_parser = crate::input::choice::<Hessian>())]
    pub hessian: Option<Hessian>,
    /// Joint position and velocity limits as bounds on qdot [default: off; `--joint-limits`
    /// alone: on].
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "on")]
    pub joint_limits: Option<Switch>,
    /// mu rule of eq. (13) [default: symmetric, the paper's].
    #[arg(long, value_parser = crate::input::choice::<MuRule>())]
    pub mu_rule: Option<MuRule>,
    /// Beta sign rule [default: bang-bang, the paper's].
    #[arg(long, value_parser = crate::input::choice::<BetaRule>())]
    pub beta_rule: Option<BetaRule>,
    /// Control settings file (TOML: tables `[loop]`, `[safety]`, `[ik]`, `[beta]`,
    /// `[solver.goldfarb-idnani]`, `[solver.clarabel]`, `[solver.osqp]`).
    #[arg(long, alias = "ik-settings")]
    pub settings: Option<PathBuf>,
}

impl BackendArgs {
    /// The back-end and its settings: the file (or the defaults), then the options given.
    pub fn parse(&self) -> Result<(Backend, ControlSettings), Error> {
        let mut s = match &self.settings {
            Some(p) => {
                let text = ivf_kinematics::input_file::read_text(p)
                    .map_err(|e| Error::input(format!("--settings {e}")))?;
                ControlSettings::from_toml_str(&text)
                    .map_err(|e| Error::input(format!("--settings {}: {e}", p.display())))?
            }
            None => ControlSettings::default(),
        };
        if let Some(g) = self.gradient {
            s.beta.gradient = g;
        }
        if let Some(h) = self.hessian {
            s.ik.hessian = h;
        }
        if let Some(j) = self.joint_limits {
            s.ik.joint_limits = j.is_on();
        }
        if let Some(m) = self.mu_rule {
            s.beta.mu_rule = m;
        }
        if let Some(b) = self.beta_rule {
            s.beta.rule = b;
        }
        s.validate().map_err(|e| match &self.settings {
            Some(p) => Error::input(format!(
                "--settings {} (with the options given): {e}",
                p.display()
            )),
            None => Error::from(e),
        })?;
        ivf_results::error::require_backend(self.backend)?;
        Ok((self.backend, s))
    }
}

/// Run `ivf step`.
pub fn run(args: &StepArgs) -> Result<String, Error> {
    let s = args.state.parse()?;
    let (kind, settings) = args.backend.parse()?;
    let c = Controller::new(&s.robot, s.guidance.clone(), args.scheme, kind, settings)?;
    // One step, read by a person: report the solve's own time too.
    let mut ws = c.timed_workspace();
    let o = c.step(&mut ws, &s.q, &s.force, &s.torque, args.svf_mode)?;
    let d = &o.diagnostics;
    if args.state.json {
        let v = json!({
            "backend": kind.name(),
            "scheme": args.scheme.name(),
            "solver": ws.solver_name(),
            "qdot": o.qdot.as_slice(),
            "diagnostics": ivf_control::StepReport::of(d),
            "qp": ws.last_problem().map(ivf_qp::io::to_json),
        });
        return Ok(v.to_string());
    }
    let mut t = format!(
        "backend: {}  scheme: {}\nqdot (rad/s): {}\n",
        kind.name(),
        args.scheme.name(),
        vec_text(&o.qdot)
    );
    t += &ivf_control::report::diagnostics_text(d);
    Ok(t)
}
