//! The four guidance schemes compared in the paper (Sec. IV).

use ivf_guidance::{GuidanceOutput, GuidanceParams};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A guidance scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// I-VF: translational and rotational VF at once, with beta maintained.
    Ivf,
    /// S-VF: the same VF, translation and rotation one at a time (mode switch).
    Svf,
    /// VF: translational and rotational VF at once, no beta term.
    Vf,
    /// Adm: isotropic admittance, constant damping `d_min`, no cone.
    Adm,
}

/// S-VF's active mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SvfMode {
    /// Translation only.
    Translate,
    /// Rotation only.
    Rotate,
}

impl Scheme {
    /// Every scheme with its name.
    pub const ALL: [(&'static str, Scheme); 4] = [
        ("ivf", Scheme::Ivf),
        ("svf", Scheme::Svf),
        ("vf", Scheme::Vf),
        ("adm", Scheme::Adm),
    ];

    /// Look a scheme up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }

    /// The scheme's name.
    pub fn name(&self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, s)| s == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }

    /// Whether the beta term acts.
    pub fn beta_enabled(&self) -> bool {
        *self == Scheme::Ivf
    }

    /// Whether the cone constrains the motion.
    pub fn has_cone(&self) -> bool {
        *self != Scheme::Adm
    }

    /// Turn the fixture's output into this scheme's velocity command.
    pub fn apply(
        &self,
        out: &mut GuidanceOutput,
        params: &GuidanceParams,
        mode: SvfMode,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
    ) {
        match self {
            Scheme::Ivf | Scheme::Vf => {}
            Scheme::Svf => match mode {
                SvfMode::Translate => out.omega = Vector3::zeros(),
                SvfMode::Rotate => out.v = Vector3::zeros(),
            },
            Scheme::Adm => {
                out.damping = params.d_min;
                out.v = force / params.d_min;
                out.omega = torque * params.c;
            }
        }
    }
}
