//! The IK back-ends by name: which exist, which this build has, and how to build one.

use ivf_ik::{Classical, IkBackend, IkSettings, QpBackend};
use ivf_kinematics::Robot7;
use ivf_qp::{ClarabelSettings, ClarabelSolver, GoldfarbIdnani, GoldfarbIdnaniSettings};
use serde::{Deserialize, Serialize};

/// An IK back-end. The doc comment of each variant is its one-line description (`ivf backends`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BackendKind {
    /// Null-space projector: qdot = J+ xdot + (I - pinv(J'm) J'm) k grad beta (eq. 7)
    Classical,
    /// I-VF QP (eq. 14-16), our dense Goldfarb-Idnani dual active-set solver, warm-started
    #[value(alias = "qp-dense")]
    #[serde(alias = "qp-dense")]
    QpGoldfarbIdnani,
    /// I-VF QP with Clarabel (interior point, qdldl), data updated in place
    QpClarabel,
    /// I-VF QP with Clarabel and its faer linear solver
    QpClarabelFaer,
    /// I-VF QP with OSQP (ADMM, eps 1e-9, polished), updated and warm-started
    QpOsqp,
}

ivf_guidance::option_names!(BackendKind);

/// A back-end that this build does not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("back-end {backend} is not in this build: rebuild with --features {feature}")]
pub struct Unavailable {
    /// The back-end's name.
    pub backend: String,
    /// The cargo feature that brings it (of `ivf-control`, and of every crate above it).
    pub feature: &'static str,
}

impl BackendKind {
    /// The cargo feature a back-end needs, if any.
    pub fn feature(self) -> Option<&'static str> {
        match self {
            BackendKind::QpClarabelFaer => Some("faer"),
            BackendKind::QpOsqp => Some("osqp"),
            _ => None,
        }
    }

    /// Whether this build has it.
    // The arms' values are the build's features: without both, clippy reads them as `matches!`.
    #[allow(clippy::match_like_matches_macro)]
    pub fn available(self) -> bool {
        match self {
            BackendKind::QpClarabelFaer => cfg!(feature = "faer"),
            BackendKind::QpOsqp => cfg!(feature = "osqp"),
            _ => true,
        }
    }

    /// Whether it solves the I-VF QP (and so has a QP to show).
    pub fn is_qp(self) -> bool {
        self != BackendKind::Classical
    }

    /// Build it for `robot` with validated `settings`.
    pub fn build(
        self,
        robot: &Robot7,
        settings: IkSettings,
    ) -> Result<Box<dyn IkBackend>, Unavailable> {
        let unavailable = || Unavailable {
            backend: self.name(),
            feature: self.feature().unwrap_or("?"),
        };
        let time_solve = settings.time_solve;
        Ok(match self {
            BackendKind::Classical => Box::new(Classical::new(robot, settings)),
            BackendKind::QpGoldfarbIdnani => Box::new(QpBackend::new(
                robot,
                settings,
                GoldfarbIdnani::new(
                    GoldfarbIdnaniSettings::control_loop().measure_time(time_solve),
                ),
            )),
            BackendKind::QpClarabel => Box::new(QpBackend::new(
                robot,
                settings,
                ClarabelSolver::new(ClarabelSettings::default()),
            )),
            BackendKind::QpClarabelFaer => {
                if !self.available() {
                    return Err(unavailable());
                }
                Box::new(QpBackend::new(
                    robot,
                    settings,
                    ClarabelSolver::new(ClarabelSettings {
                        direct_solve_method: "faer",
                        ..Default::default()
                    }),
                ))
            }
            BackendKind::QpOsqp => osqp_backend(robot, settings).ok_or_else(unavailable)?,
        })
    }
}

#[cfg(feature = "osqp")]
fn osqp_backend(robot: &Robot7, settings: IkSettings) -> Option<Box<dyn IkBackend>> {
    use ivf_qp::{OsqpSettings, OsqpSolver};
    Some(Box::new(QpBackend::new(
        robot,
        settings,
        OsqpSolver::new(OsqpSettings::validation()),
    )))
}

#[cfg(not(feature = "osqp"))]
fn osqp_backend(_: &Robot7, _: IkSettings) -> Option<Box<dyn IkBackend>> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn names_agree_and_the_old_dense_name_still_parses() {
        ivf_guidance::options::serde_names_match::<BackendKind>().unwrap();
        assert_eq!(
            BackendKind::from_str("qp-dense", false),
            Ok(BackendKind::QpGoldfarbIdnani)
        );
        assert_eq!(BackendKind::QpGoldfarbIdnani.name(), "qp-goldfarb-idnani");
    }

    #[test]
    fn every_available_backend_builds_and_the_others_name_their_feature() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        for &k in BackendKind::value_variants() {
            match k.build(&robot, IkSettings::default()) {
                Ok(b) => {
                    assert!(k.available(), "{k} built without its feature");
                    assert_eq!(b.name() == "classical", !k.is_qp(), "{k}: {}", b.name());
                }
                Err(e) => {
                    assert!(!k.available(), "{k}: {e}");
                    assert_eq!(Some(e.feature), k.feature());
                }
            }
        }
    }
}
