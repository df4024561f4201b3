//! Everything the guidance layer computes at one state (`ivf inspect`): the guidance frame
//! (eq. 1-3), the regulated force and damping (eq. 4-5), the commanded twist, beta (eq. 8) with
//! its gradient and Hessian by both methods. One typed report, serialised as JSON or shown as
//! text.

use crate::{Backend, ControlError, ControlSettings, Controller, Scheme, StepError, SvfMode};
use ivf_guidance::{beta, GradientMethod, Guidance, HessianMethod};
use ivf_kinematics::{KinematicsData, Robot7, Q7};
use nalgebra::{SMatrix, Vector3};
use serde::Serialize;

/// The guidance layer at one state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// TCP position (m).
    pub tcp: [f64; 3],
    /// Guidance frame: `eta`, toward the apex.
    pub eta: [f64; 3],
    /// Guidance frame: `delta`, toward the cone axis.
    pub delta: [f64; 3],
    /// Guidance frame: `h`.
    pub h: [f64; 3],
    /// Cone radius at the TCP (m).
    pub radius: f64,
    /// Distance to the cone axis (m).
    pub dist_axis: f64,
    /// Distance to the target (m).
    pub dist_target: f64,
    /// Regulation coefficient `c_a`.
    pub c_a: f64,
    /// Regulation coefficient `c_p`.
    pub c_p: f64,
    /// Regulated force (N).
    pub f_r: [f64; 3],
    /// Variable damping (N s/m).
    pub damping: f64,
    /// Commanded linear velocity (m/s).
    pub v: [f64; 3],
    /// Commanded angular velocity (rad/s).
    pub omega: [f64; 3],
    /// Rotation still to do, as a rotation vector (rad).
    pub g: [f64; 3],
    /// beta (deg), none where undefined.
    pub beta_deg: Option<f64>,
    /// `d beta / d q`, analytic.
    pub grad_beta_analytic: Option<[f64; 7]>,
    /// `d beta / d q`, by central differences.
    pub grad_beta_numeric: Option<[f64; 7]>,
    /// Hessian of beta, analytic (rows).
    pub hessian_beta: Option<[[f64; 7]; 7]>,
    /// Hessian of beta, numeric (rows).
    pub hessian_beta_numeric: Option<[[f64; 7]; 7]>,
    /// Why beta is undefined, if it is.
    pub beta_undefined: Option<String>,
}

/// Why a state cannot be inspected.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// The controller refused the settings.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The step refused the state.
    #[error(transparent)]
    Step(#[from] StepError),
}

fn rows(m: &SMatrix<f64, 7, 7>) -> [[f64; 7]; 7] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl Inspection {
    /// The guidance layer of one I-VF control step at `q` (with `kin` its kinematics) under the
    /// wrench `(force, torque)`.
    pub fn at(
        robot: &Robot7,
        guidance: &Guidance,
        q: &Q7,
        kin: &KinematicsData<7>,
        (force, torque): (&Vector3<f64>, &Vector3<f64>),
    ) -> Result<Self, InspectError> {
        let target = &guidance.fixture.target;
        let c = Controller::new(
            robot,
            guidance.clone(),
            Scheme::Ivf,
            Backend::CLASSICAL,
            ControlSettings::default(),
        )?;
        let out = c
            .step(&mut c.workspace(), q, force, torque, SvfMode::Translate)?
            .guidance;
        let mut scratch = kin.clone();
        let pose = beta::PoseToTarget::new(q, kin, target);
        let analytic = beta::gradient(GradientMethod::Analytic, robot, &pose, &mut scratch);
        let numeric = beta::gradient(GradientMethod::Numeric, robot, &pose, &mut scratch);
        let hess = beta::hessian(HessianMethod::Analytic, robot, &pose, &mut scratch);
        let hess_numeric = beta::hessian(HessianMethod::Numeric, robot, &pose, &mut scratch);
        let value = beta::beta(&kin.tcp, target);
        let f = &out.frame;
        Ok(Inspection {
            tcp: kin.tcp.translation.into(),
            eta: f.eta.into(),
            delta: f.delta.into(),
            h: f.h.into(),
            radius: f.radius,
            dist_axis: f.dist_axis,
            dist_target: f.dist_target,
            c_a: out.force.c_a,
            c_p: out.force.c_p,
            f_r: out.force.f_r.into(),
            damping: out.damping,
            v: out.v.into(),
            omega: out.omega.into(),
            g: out.g.into(),
            beta_deg: value.as_ref().ok().map(|b| b.beta.to_degrees()),
            grad_beta_analytic: analytic.as_ref().ok().map(|g| g.grad.into()),
            grad_beta_numeric: numeric.as_ref().ok().map(|g| g.grad.into()),
            hessian_beta: hess.as_ref().ok().map(rows),
            hessian_beta_numeric: hess_numeric.as_ref().ok().map(rows),
            beta_undefined: value
                .err()
                .map(|e| e.to_string())
                .or_else(|| analytic.err().map(|e| e.to_string())),
        })
    }

    /// The inspection as text, one quantity a line.
    pub fn text(&self) -> String {
        let v = |x: &[f64]| {
            let parts: Vec<String> = x.iter().map(|x| format!("{x:+.6}")).collect();
            format!("[{}]", parts.join(", "))
        };
        let mut t = format!("TCP position (m):       {}\n", v(&self.tcp));
        t += &format!("guidance frame  eta:    {}\n", v(&self.eta));
        t += &format!("                delta:  {}\n", v(&self.delta));
        t += &format!("                h:      {}\n", v(&self.h));
        t += &format!(
            "cone radius r (m):      {:.6}\n|e| to axis (m):        {:.6}\n|p_g - p_e| (m):        {:.6}\n",
            self.radius, self.dist_axis, self.dist_target
        );
        t += &format!("c_a: {:.6}   c_p: {:.6}\n", self.c_a, self.c_p);
        t += &format!("f_r (N):                {}\n", v(&self.f_r));
        t += &format!("damping (N s/m):        {:.3}\n", self.damping);
        t += &format!("v (m/s):                {}\n", v(&self.v));
        t += &format!("g (rad):                {}\n", v(&self.g));
        t += &format!("omega (rad/s):          {}\n", v(&self.omega));
        let undefined = self.beta_undefined.as_deref().unwrap_or("undefined");
        match self.beta_deg {
            Some(b) => t += &format!("beta (deg):             {b:.6}\n"),
            None => t += &format!("beta:                   {undefined}\n"),
        }
        match (self.grad_beta_analytic, self.grad_beta_numeric) {
            (Some(a), Some(n)) => {
                t += &format!("grad beta analytic:     {}\n", v(&a));
                t += &format!("grad beta numeric:      {}\n", v(&n));
            }
            _ => t += &format!("grad beta:              {undefined}\n"),
        }
        if let (Some(h), Some(n)) = (self.hessian_beta, self.hessian_beta_numeric) {
            t += "hessian beta (analytic):\n";
            for row in &h {
                t += &format!("  {}\n", v(row));
            }
            let gap = h
                .iter()
                .flatten()
                .zip(n.iter().flatten())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            t += &format!("hessian beta, largest |analytic - numeric|: {gap:.3e}\n");
        }
        t.trim_end().to_string()
    }
}
