//! `ivf inspect`: everything the guidance layer computes at one state.

use crate::state::StateArgs;
use ivf_control::{Backend, Controller, Scheme};
use ivf_guidance::{beta, GradientMethod, HessianMethod};
use ivf_results::Error;
use serde_json::{json, Value};

pub use ivf_harness::json::mat_json;

/// Format a vector for text output.
pub fn vec_text<R: nalgebra::Dim, S: nalgebra::RawStorage<f64, R>>(
    v: &nalgebra::Vector<f64, R, S>,
) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:+.6}")).collect();
    format!("[{}]", parts.join(", "))
}

/// Run `ivf inspect`.
pub fn run(args: &StateArgs) -> Result<String, Error> {
    let s = args.parse()?;
    let target = &s.guidance.fixture.target;
    // The guidance output of one control step (the I-VF scheme passes the fixture's command).
    let c = Controller::new(
        &s.robot,
        s.guidance.clone(),
        Scheme::Ivf,
        Backend::CLASSICAL,
        ivf_control::ControlSettings::default(),
    )?;
    let out = c
        .step(
            &mut c.workspace(),
            &s.q,
            &s.force,
            &s.torque,
            ivf_control::SvfMode::Translate,
        )?
        .guidance;
    let mut scratch = s.kin.clone();
    let pose = beta::PoseToTarget::new(&s.q, &s.kin, target);
    let analytic = beta::gradient(GradientMethod::Analytic, &s.robot, &pose, &mut scratch);
    let numeric = beta::gradient(GradientMethod::Numeric, &s.robot, &pose, &mut scratch);
    let hess = beta::hessian(HessianMethod::Analytic, &s.robot, &pose, &mut scratch);
    let hess_numeric = beta::hessian(HessianMethod::Numeric, &s.robot, &pose, &mut scratch);
    let beta_value = beta::beta(&s.kin.tcp, target);
    let f = &out.frame;
    if args.json {
        let or_reason = |r: Result<Value, ivf_guidance::BetaUndefined>| r.unwrap_or(Value::Null);
        let v = json!({
            "eta": mat_json(&f.eta), "delta": mat_json(&f.delta), "h": mat_json(&f.h),
            "radius": f.radius, "dist_axis": f.dist_axis, "dist_target": f.dist_target,
            "c_a": out.force.c_a, "c_p": out.force.c_p, "f_r": mat_json(&out.force.f_r),
            "damping": out.damping, "v": mat_json(&out.v), "omega": mat_json(&out.omega), "g": mat_json(&out.g),
            "beta_deg": or_reason(beta_value.map(|b| json!(b.beta.to_degrees()))),
            "grad_beta_analytic": or_reason(analytic.map(|g| mat_json(&g.grad))),
            "grad_beta_numeric": or_reason(numeric.map(|g| mat_json(&g.grad))),
            "hessian_beta": or_reason(hess.map(|h| mat_json(&h))),
            "hessian_beta_numeric": or_reason(hess_numeric.map(|h| mat_json(&h))),
            "beta_undefined": beta_value.err().map(|e| e.to_string()).or_else(|| analytic.err().map(|e| e.to_string())),
        });
        return Ok(v.to_string());
    }
    let mut t = String::new();
    t += &format!(
        "TCP position (m):       {}\n",
        vec_text(&s.kin.tcp.translation)
    );
    t += &format!("guidance frame  eta:    {}\n", vec_text(&f.eta));
    t += &format!("                delta:  {}\n", vec_text(&f.delta));
    t += &format!("                h:      {}\n", vec_text(&f.h));
    t += &format!("cone radius r (m):      {:.6}\n|e| to axis (m):        {:.6}\n|p_g - p_e| (m):        {:.6}\n", f.radius, f.dist_axis, f.dist_target);
    t += &format!("c_a: {:.6}   c_p: {:.6}\n", out.force.c_a, out.force.c_p);
    t += &format!("f_r (N):                {}\n", vec_text(&out.force.f_r));
    t += &format!("damping (N s/m):        {:.3}\n", out.damping);
    t += &format!("v (m/s):                {}\n", vec_text(&out.v));
    t += &format!("g (rad):                {}\n", vec_text(&out.g));
    t += &format!("omega (rad/s):          {}\n", vec_text(&out.omega));
    match beta_value {
        Ok(b) => t += &format!("beta (deg):             {:.6}\n", b.beta.to_degrees()),
        Err(e) => t += &format!("beta:                   {e}\n"),
    }
    match (analytic, numeric) {
        (Ok(a), Ok(n)) => {
            t += &format!("grad beta analytic:     {}\n", vec_text(&a.grad));
            t += &format!("grad beta numeric:      {}\n", vec_text(&n.grad));
        }
        (Err(e), _) | (_, Err(e)) => t += &format!("grad beta:              {e}\n"),
    }
    if let (Ok(h), Ok(n)) = (hess, hess_numeric) {
        t += "hessian beta (analytic):\n";
        for i in 0..7 {
            t += &format!("  {}\n", vec_text(&h.row(i).transpose()));
        }
        t += &format!(
            "hessian beta, largest |analytic - numeric|: {:.3e}\n",
            (h - n).amax()
        );
    }
    Ok(t.trim_end().to_string())
}
