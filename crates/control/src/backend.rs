//! The IK back-ends by name: a method (classical projector or the I-VF QP), for the QP a solver,
//! for Clarabel a linear solver; which exist, which this build has, and how to build one.

use crate::solver_settings::SolverSettings;
use ivf_ik::{BackendSettings, Classical, IkBackend, QpBackend};
use ivf_kinematics::Robot7;
use ivf_qp::{GoldfarbIdnani, LinearSolver, SolverKind};

/// An IK back-end: the method and, for the QP, its solver. Named on the command line and in
/// result rows as `classical`, `qp-goldfarb-idnani`, `qp-clarabel`, `qp-clarabel-faer`,
/// `qp-osqp` ([`Backend::ALL`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Null-space projector: qdot = J+ xdot + (I - pinv(J'm) J'm) k grad beta (eq. 7).
    Classical,
    /// The I-VF QP (eq. 14-16) with a solver.
    Qp(SolverKind),
}

/// A back-end that this build does not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("back-end {backend} is not in this build: rebuild with --features {feature}")]
pub struct Unavailable {
    /// The back-end's name.
    pub backend: &'static str,
    /// The cargo feature that brings it (of `ivf-control`, and of every crate above it).
    pub feature: &'static str,
}

/// A back-end name that is none of [`Backend::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("back-end {0:?}: expected one of {names}", names = Backend::ALL.map(Backend::name).join(", "))]
pub struct UnknownBackend(pub String);

impl Backend {
    /// The classical projector.
    pub const CLASSICAL: Backend = Backend::Classical;
    /// The QP with our Goldfarb-Idnani solver.
    pub const QP_GOLDFARB_IDNANI: Backend = Backend::Qp(SolverKind::GoldfarbIdnani);
    /// The QP with Clarabel and QDLDL.
    pub const QP_CLARABEL: Backend = Backend::Qp(SolverKind::Clarabel(LinearSolver::Qdldl));
    /// The QP with Clarabel and faer's LDL' (feature `faer`).
    pub const QP_CLARABEL_FAER: Backend = Backend::Qp(SolverKind::Clarabel(LinearSolver::Faer));
    /// The QP with OSQP (feature `osqp`).
    pub const QP_OSQP: Backend = Backend::Qp(SolverKind::Osqp);

    /// Every back-end, in the order `ivf backends` lists them.
    pub const ALL: [Backend; 5] = [
        Self::CLASSICAL,
        Self::QP_GOLDFARB_IDNANI,
        Self::QP_CLARABEL,
        Self::QP_CLARABEL_FAER,
        Self::QP_OSQP,
    ];

    /// Its one name (command line, files, result rows).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Classical => "classical",
            Backend::Qp(SolverKind::GoldfarbIdnani) => "qp-goldfarb-idnani",
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Qdldl)) => "qp-clarabel",
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Faer)) => "qp-clarabel-faer",
            Backend::Qp(SolverKind::Osqp) => "qp-osqp",
        }
    }

    /// Its one-line description (`ivf backends`).
    pub fn description(self) -> &'static str {
        match self {
            Backend::Classical => {
                "Null-space projector: qdot = J+ xdot + (I - pinv(J'm) J'm) k grad beta (eq. 7)"
            }
            Backend::Qp(SolverKind::GoldfarbIdnani) => {
                "I-VF QP (eq. 14-16), our dense Goldfarb-Idnani dual active-set solver, warm-started"
            }
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Qdldl)) => {
                "I-VF QP with Clarabel (interior point, qdldl), data updated in place"
            }
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Faer)) => {
                "I-VF QP with Clarabel and its faer linear solver"
            }
            Backend::Qp(SolverKind::Osqp) => {
                "I-VF QP with OSQP (ADMM, eps 1e-9, polished), updated and warm-started"
            }
        }
    }

    /// The cargo feature a back-end needs, if any.
    pub fn feature(self) -> Option<&'static str> {
        // This crate's features carry the solver crate's names.
        match self {
            Backend::Classical => None,
            Backend::Qp(k) => k.feature(),
        }
    }

    /// Whether this build has it.
    // The arms' values are the build's features: without both, clippy reads them as `matches!`.
    #[allow(clippy::match_like_matches_macro)]
    pub fn available(self) -> bool {
        match self {
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Qdldl)) => cfg!(feature = "clarabel"),
            Backend::Qp(SolverKind::Clarabel(LinearSolver::Faer)) => cfg!(feature = "faer"),
            Backend::Qp(SolverKind::Osqp) => cfg!(feature = "osqp"),
            _ => true,
        }
    }

    /// Every back-end a line: its name, what it is, and if this build lacks it, the build that
    /// has it (`ivf backends`).
    pub fn listing() -> String {
        Backend::ALL
            .iter()
            .map(|k| {
                let have = match k.feature() {
                    Some(f) if !k.available() => {
                        format!(
                            " [not in this build: cargo build --release -p ivf-cli --features {f}]"
                        )
                    }
                    _ => String::new(),
                };
                format!("{:<20} {}{have}", k.name(), k.description())
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Whether it solves the I-VF QP (and so has a QP to show).
    pub fn is_qp(self) -> bool {
        self != Backend::Classical
    }

    /// `Err` when this build lacks it.
    pub fn require(self) -> Result<(), Unavailable> {
        if self.available() {
            Ok(())
        } else {
            Err(Unavailable {
                backend: self.name(),
                feature: self.feature().unwrap_or("?"),
            })
        }
    }

    /// Build it for `robot` with validated `settings`; the QP solver takes its settings from
    /// `solver`. With `time_solve` the back-end times its solve on its own (instrumentation,
    /// `StepDiagnostics::solve_time`; Clarabel and OSQP report their own timers regardless).
    pub fn build(
        self,
        robot: &Robot7,
        settings: BackendSettings,
        solver: &SolverSettings,
        time_solve: bool,
    ) -> Result<Box<dyn IkBackend>, Unavailable> {
        self.require()?;
        Ok(match self {
            Backend::Classical => {
                Box::new(Classical::new(robot, settings).timing_solves(time_solve))
            }
            Backend::Qp(SolverKind::GoldfarbIdnani) => Box::new(QpBackend::new(
                robot,
                settings,
                GoldfarbIdnani::new(solver.goldfarb_idnani.measure_time(time_solve)),
            )),
            Backend::Qp(SolverKind::Clarabel(linear_solver)) => {
                clarabel_backend(robot, settings, solver, linear_solver)
            }
            Backend::Qp(SolverKind::Osqp) => osqp_backend(robot, settings, solver),
        })
    }
}

impl std::str::FromStr for Backend {
    type Err = UnknownBackend;

    /// A back-end by its name; an unknown one lists the names.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| UnknownBackend(s.to_string()))
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Backend {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Backend {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(feature = "clarabel")]
fn clarabel_backend(
    robot: &Robot7,
    settings: BackendSettings,
    solver: &SolverSettings,
    linear_solver: LinearSolver,
) -> Box<dyn IkBackend> {
    Box::new(QpBackend::new(
        robot,
        settings,
        ivf_qp::ClarabelSolver::new(ivf_qp::ClarabelSettings {
            linear_solver,
            ..solver.clarabel.clone()
        }),
    ))
}

#[cfg(not(feature = "clarabel"))]
fn clarabel_backend(
    _: &Robot7,
    _: BackendSettings,
    _: &SolverSettings,
    _: LinearSolver,
) -> Box<dyn IkBackend> {
    unreachable!("Backend::require refuses qp-clarabel in a build without feature clarabel")
}

#[cfg(feature = "osqp")]
fn osqp_backend(
    robot: &Robot7,
    settings: BackendSettings,
    solver: &SolverSettings,
) -> Box<dyn IkBackend> {
    Box::new(QpBackend::new(
        robot,
        settings,
        ivf_qp::OsqpSolver::new(solver.osqp),
    ))
}

#[cfg(not(feature = "osqp"))]
fn osqp_backend(_: &Robot7, _: BackendSettings, _: &SolverSettings) -> Box<dyn IkBackend> {
    unreachable!("Backend::require refuses qp-osqp in a build without feature osqp")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_an_unknown_one_lists_them() {
        for b in Backend::ALL {
            assert_eq!(b.name().parse::<Backend>(), Ok(b));
            let json = serde_json::to_string(&b).unwrap();
            assert_eq!(serde_json::from_str::<Backend>(&json).unwrap(), b);
        }
        assert!("qp-dense".parse::<Backend>().is_err());
        let e = "qp-daqp".parse::<Backend>().unwrap_err();
        assert!(e.to_string().contains("\"qp-daqp\""), "{e}");
        assert!(e.to_string().ends_with("qp-clarabel-faer, qp-osqp"), "{e}");
    }

    #[test]
    fn every_available_backend_builds_and_the_others_name_their_feature() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        for k in Backend::ALL {
            match k.build(
                &robot,
                BackendSettings::default(),
                &SolverSettings::default(),
                false,
            ) {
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
