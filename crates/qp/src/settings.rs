//! Settings of the wrapped solvers (Clarabel, OSQP), apart from the solvers themselves: a
//! configuration file can name them in a build that lacks the solver (and is told so when it
//! builds one).

/// Whether data is updated in place when the layout allows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum UpdateMode {
    /// Update `P`, `q`, `A`, `b` in place when the row layout is unchanged.
    Update,
    /// Build a new solver for every problem.
    Rebuild,
}

/// Clarabel's direct linear solver for its KKT systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum LinearSolver {
    /// QDLDL (sparse LDL', Clarabel's default).
    #[default]
    Qdldl,
    /// faer's sparse LDL' (needs the `faer` feature).
    Faer,
}

impl LinearSolver {
    /// Clarabel's name for it (`direct_solve_method`).
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Qdldl => "qdldl",
            LinearSolver::Faer => "faer",
        }
    }
}

/// Settings of the Clarabel wrapper, with defaults.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ClarabelSettings {
    /// In-place updates or rebuilds.
    pub mode: UpdateMode,
    /// Clarabel's direct linear solver.
    pub linear_solver: LinearSolver,
    /// Absolute and relative gap and feasibility tolerances.
    pub tol: f64,
    /// Iteration limit.
    pub max_iter: u32,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        Self {
            mode: UpdateMode::Update,
            linear_solver: LinearSolver::Qdldl,
            tol: 1e-10,
            max_iter: 100,
        }
    }
}

/// Settings of the OSQP wrapper, with defaults; [`OsqpSettings::validation`] for agreement runs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct OsqpSettings {
    /// Absolute tolerance.
    pub eps_abs: f64,
    /// Relative tolerance.
    pub eps_rel: f64,
    /// ADMM iteration limit.
    pub max_iter: u32,
    /// Polish the ADMM solution on its active set.
    pub polish: bool,
    /// Warm-start from the previous solution.
    pub warm_start: bool,
    /// Iterations between rho updates; `None` is OSQP's automatic choice, which depends on the
    /// measured setup time, so the iteration path (and a `MaxIterations` near the limit) varies
    /// with the machine's load.
    pub adaptive_rho_interval: Option<u32>,
}

impl Default for OsqpSettings {
    fn default() -> Self {
        Self {
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            max_iter: 4000,
            polish: true,
            warm_start: true,
            adaptive_rho_interval: None,
        }
    }
}

impl OsqpSettings {
    /// Tight tolerances (1e-9) for validation runs, and a fixed rho-update interval (25, OSQP's
    /// termination-check interval) so that a run repeats exactly whatever the load.
    pub fn validation() -> Self {
        Self {
            eps_abs: 1e-9,
            eps_rel: 1e-9,
            max_iter: 100_000,
            adaptive_rho_interval: Some(25),
            ..Self::default()
        }
    }
}
