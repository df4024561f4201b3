//! The four guidance schemes compared in the paper (Sec. IV), and I-VF with its beta term off
//! (the control arm that separates what the beta term does from what moving and turning at
//! once does): what acts between the guidance layer and the IK back-end.

use ivf_guidance::{GuidanceOutput, GuidanceParams};
use nalgebra::Vector3;

ivf_guidance::option_enum! {
    /// A guidance scheme.
    #[derive(Hash, PartialOrd, Ord)]
    pub enum Scheme {
        /// I-VF: translational and rotational VF at once, with beta maintained.
        Ivf,
        /// S-VF: the same VF, translation and rotation one at a time (mode switch).
        Svf,
        /// VF: translational and rotational VF at once, no beta term.
        Vf,
        /// Adm: isotropic admittance, constant damping `d_min`, no cone.
        Adm,
        /// I-VF with the beta term off (ours): the command of VF, met by the operator strategy
        /// of I-VF, so that a difference to I-VF is the beta term's and its wait's together.
        IvfNobeta,
        /// `ivf-nobeta` whose contact phase lasts exactly as long as its I-VF partner's (same
        /// subject, trial and noise; ours): `ivf-nobeta-wait - ivf` is the beta term's effect at
        /// equal waiting, `ivf-nobeta - ivf-nobeta-wait` the wait's.
        IvfNobetaWait,
    }
}

ivf_guidance::option_enum! {
    /// S-VF's active mode (the operator's switch; ignored by the other schemes).
    #[derive(Default)]
    pub enum SvfMode {
        /// Translation only.
        #[default]
        Translate,
        /// Rotation (the translation under its fixture, or held: `svf_rotate`).
        Rotate,
    }
}

impl Scheme {
    /// Whether the beta term acts.
    pub fn beta_enabled(&self) -> bool {
        *self == Scheme::Ivf
    }

    /// Whether the operator uses I-VF's strategy (a gentle contact phase first, then the push).
    pub fn ivf_strategy(&self) -> bool {
        matches!(
            self,
            Scheme::Ivf | Scheme::IvfNobeta | Scheme::IvfNobetaWait
        )
    }

    /// Whether its operator's contact phase lasts as long as its I-VF partner's.
    pub fn waits_as_ivf(&self) -> bool {
        *self == Scheme::IvfNobetaWait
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
            Scheme::Ivf | Scheme::Vf | Scheme::IvfNobeta | Scheme::IvfNobetaWait => {}
            Scheme::Svf => match mode {
                SvfMode::Translate => out.omega = Vector3::zeros(),
                SvfMode::Rotate => {
                    if params.svf_rotate == ivf_guidance::SvfRotate::Locked {
                        out.v = Vector3::zeros()
                    }
                }
            },
            Scheme::Adm => {
                out.damping = params.d_min;
                out.v = force / params.d_min;
                out.omega = torque * params.c;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use strum::VariantArray;
    #[test]
    fn names_agree_on_the_command_line_and_in_files() {
        ivf_guidance::options::assert_serde_names::<Scheme>();
        let names: Vec<&str> = Scheme::VARIANTS.iter().map(Scheme::name).collect();
        assert_eq!(
            names,
            ["ivf", "svf", "vf", "adm", "ivf-nobeta", "ivf-nobeta-wait"]
        );
    }

    #[test]
    fn each_scheme_shapes_the_command_as_the_paper_says() {
        let params = GuidanceParams::default();
        let target = ivf_guidance::Target::from_rotation_vector(
            Vector3::new(0.3, 0.0, 0.0),
            Vector3::new(0.0, 0.4, 0.2),
        );
        let g = ivf_guidance::Guidance::new(params.clone(), &Vector3::zeros(), target).unwrap();
        let (f, tau) = (Vector3::new(3.0, 0.5, -1.0), Vector3::new(0.0, 0.2, 0.1));
        let tcp = ivf_kinematics::Frame::from_translation(Vector3::new(0.05, 0.001, 0.0));
        let base = g.evaluate(&mut Default::default(), &tcp, &f, &tau);
        assert!(base.v.norm() > 0.0 && base.omega.norm() > 0.0 && base.damping != params.d_min);
        let run = |s: Scheme, mode| {
            let mut out = base;
            s.apply(&mut out, &params, mode, &f, &tau);
            out
        };
        for s in [Scheme::Ivf, Scheme::Vf, Scheme::IvfNobeta] {
            assert_eq!(
                run(s, SvfMode::Rotate),
                base,
                "{s}: the fixture's command unchanged"
            );
        }
        let t = run(Scheme::Svf, SvfMode::Translate);
        assert_eq!((t.v, t.omega), (base.v, Vector3::zeros()));
        // Rotation mode: the translation stays under its fixture (the default), or is held.
        let r = run(Scheme::Svf, SvfMode::Rotate);
        assert_eq!((r.v, r.omega), (base.v, base.omega));
        let locked = GuidanceParams {
            svf_rotate: ivf_guidance::SvfRotate::Locked,
            ..params.clone()
        };
        let mut r = base;
        Scheme::Svf.apply(&mut r, &locked, SvfMode::Rotate, &f, &tau);
        assert_eq!((r.v, r.omega), (Vector3::zeros(), base.omega));
        let a = run(Scheme::Adm, SvfMode::Translate);
        assert_eq!(a.damping, params.d_min);
        assert!((a.v - f / params.d_min).amax() < 1e-15);
        assert!((a.omega - tau * params.c).amax() < 1e-15);
        assert!(Scheme::Ivf.beta_enabled() && !Scheme::Vf.beta_enabled());
        assert!(!Scheme::IvfNobeta.beta_enabled() && Scheme::IvfNobeta.has_cone());
        assert!(Scheme::Ivf.ivf_strategy() && Scheme::IvfNobeta.ivf_strategy());
        assert!(!Scheme::Vf.ivf_strategy() && !Scheme::Svf.ivf_strategy());
        assert!(!Scheme::Adm.has_cone() && Scheme::Svf.has_cone());
    }
}
