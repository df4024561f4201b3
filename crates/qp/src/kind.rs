//! The QP solvers of the workbench by name: the one option enum that back-ends
//! (`qp-goldfarb-idnani`, ...), `ivf bench-problems` and sweeps name a solver by.

use crate::LinearSolver;

/// A QP solver of the workbench.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolverKind {
    /// Our dense Goldfarb-Idnani dual active-set solver, warm-started.
    GoldfarbIdnani,
    /// Clarabel (interior point), data updated in place, with its linear solver.
    Clarabel(LinearSolver),
    /// OSQP (ADMM), updated and warm-started.
    Osqp,
}

/// A solver name that is not one of [`SolverKind::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("solver {0:?}: expected one of {names}", names = SolverKind::names())]
pub struct UnknownSolver(pub String);

impl SolverKind {
    /// Every solver, in the order they are listed.
    pub const ALL: [SolverKind; 4] = [
        SolverKind::GoldfarbIdnani,
        SolverKind::Clarabel(LinearSolver::Qdldl),
        SolverKind::Clarabel(LinearSolver::Faer),
        SolverKind::Osqp,
    ];

    /// Its name: `goldfarb-idnani`, `clarabel`, `clarabel-faer`, `osqp`.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::GoldfarbIdnani => "goldfarb-idnani",
            SolverKind::Clarabel(LinearSolver::Qdldl) => "clarabel",
            SolverKind::Clarabel(LinearSolver::Faer) => "clarabel-faer",
            SolverKind::Osqp => "osqp",
        }
    }

    /// The names, comma-separated (for messages).
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
    }

    /// The cargo feature of this crate that builds it (none: always built).
    pub fn feature(self) -> Option<&'static str> {
        match self {
            SolverKind::GoldfarbIdnani => None,
            SolverKind::Clarabel(LinearSolver::Qdldl) => Some("clarabel"),
            SolverKind::Clarabel(LinearSolver::Faer) => Some("faer"),
            SolverKind::Osqp => Some("osqp"),
        }
    }

    /// Whether this build of the crate has it.
    // The arms' values are the build's features: without them, clippy reads them as `matches!`.
    #[allow(clippy::match_like_matches_macro)]
    pub fn available(self) -> bool {
        match self {
            SolverKind::GoldfarbIdnani => true,
            SolverKind::Clarabel(LinearSolver::Qdldl) => cfg!(feature = "clarabel"),
            SolverKind::Clarabel(LinearSolver::Faer) => cfg!(feature = "faer"),
            SolverKind::Osqp => cfg!(feature = "osqp"),
        }
    }

    /// Whether it keeps state that warm-starts the next solve.
    pub fn warm_starts(self) -> bool {
        matches!(self, SolverKind::GoldfarbIdnani | SolverKind::Osqp)
    }
}

impl std::str::FromStr for SolverKind {
    type Err = UnknownSolver;

    /// A solver by its name; an unknown one lists the names.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownSolver(s.to_string()))
    }
}

impl std::fmt::Display for SolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_solver_parses_from_its_name_and_an_unknown_one_lists_them() {
        for k in SolverKind::ALL {
            assert_eq!(k.name().parse::<SolverKind>(), Ok(k));
        }
        let e = "cplex".parse::<SolverKind>().unwrap_err().to_string();
        assert_eq!(
            e,
            "solver \"cplex\": expected one of goldfarb-idnani, clarabel, clarabel-faer, osqp"
        );
        assert!(SolverKind::GoldfarbIdnani.available());
    }
}
