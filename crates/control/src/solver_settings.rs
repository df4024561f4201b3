//! The QP solvers' settings, as a back-end builds them (`[solver.goldfarb-idnani]`,
//! `[solver.clarabel]`, `[solver.osqp]` in files). Each table starts from the control loop's
//! defaults, so a file names only what it changes.

use ivf_qp::{ClarabelSettings, GoldfarbIdnaniSettings, OsqpSettings};
use serde::{Deserialize, Serialize};

/// Settings of each QP solver a back-end may use.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub struct SolverSettings {
    /// Our solver: [`GoldfarbIdnaniSettings::control_loop`] (no residuals, no refinement; its
    /// own timer follows `time_solve`).
    pub goldfarb_idnani: GoldfarbIdnaniSettings,
    /// Clarabel: its wrapper's defaults (tolerance 1e-10, in-place updates). The linear solver
    /// is the back-end's (`qp-clarabel` or `qp-clarabel-faer`), not this table's.
    pub clarabel: ClarabelSettings,
    /// OSQP: [`OsqpSettings::validation`] (eps 1e-9, a fixed rho interval).
    pub osqp: OsqpSettings,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            goldfarb_idnani: GoldfarbIdnaniSettings::control_loop(),
            clarabel: ClarabelSettings::default(),
            osqp: OsqpSettings::validation(),
        }
    }
}

/// A table over a default value: the default's fields, replaced by those the table names.
fn over_default<T, E>(base: &T, table: Option<toml::Table>, name: &str) -> Result<T, E>
where
    T: Clone + Serialize + serde::de::DeserializeOwned,
    E: serde::de::Error,
{
    let Some(table) = table else {
        return Ok(base.clone());
    };
    let mut merged = toml::Table::try_from(base).map_err(E::custom)?;
    merged.extend(table);
    T::deserialize(toml::Value::Table(merged)).map_err(|e| E::custom(format!("solver.{name}: {e}")))
}

impl<'de> Deserialize<'de> for SolverSettings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields, rename_all = "kebab-case")]
        struct Tables {
            goldfarb_idnani: Option<toml::Table>,
            clarabel: Option<toml::Table>,
            osqp: Option<toml::Table>,
        }
        let t = Tables::deserialize(d)?;
        let base = SolverSettings::default();
        Ok(SolverSettings {
            goldfarb_idnani: over_default(
                &base.goldfarb_idnani,
                t.goldfarb_idnani,
                "goldfarb-idnani",
            )?,
            clarabel: over_default(&base.clarabel, t.clarabel, "clarabel")?,
            osqp: over_default(&base.osqp, t.osqp, "osqp")?,
        })
    }
}

impl SolverSettings {
    /// Check the ranges a solver cannot work with; the error names the field.
    pub fn validate(&self) -> Result<(), ivf_ik::SettingsError> {
        use ivf_ik::settings::check;
        let g = &self.goldfarb_idnani;
        check(
            "solver.goldfarb-idnani.max_iter",
            f64::from(g.max_iter),
            (1..=10_000).contains(&g.max_iter),
            "1 to 10000 iterations",
        )?;
        check(
            "solver.goldfarb-idnani.primal_tol",
            g.primal_tol,
            (1e-15..1.0).contains(&g.primal_tol),
            "a tolerance in [1e-15, 1)",
        )?;
        check(
            "solver.goldfarb-idnani.reflect_max_spread",
            g.reflect_max_spread,
            (0.0..=1e12).contains(&g.reflect_max_spread),
            "a spread in [0, 1e12] (0: always rotate, 1e12: reflect in practice always)",
        )?;
        let c = &self.clarabel;
        check(
            "solver.clarabel.tol",
            c.tol,
            (1e-15..1.0).contains(&c.tol),
            "a tolerance in [1e-15, 1)",
        )?;
        check(
            "solver.clarabel.max_iter",
            f64::from(c.max_iter),
            (1..=10_000).contains(&c.max_iter),
            "1 to 10000 iterations",
        )?;
        let o = &self.osqp;
        check(
            "solver.osqp.eps_abs",
            o.eps_abs,
            o.eps_abs >= 0.0 && o.eps_abs < 1.0,
            "a tolerance in [0, 1)",
        )?;
        check(
            "solver.osqp.eps_rel",
            o.eps_rel,
            o.eps_rel >= 0.0 && o.eps_rel < 1.0 && o.eps_abs + o.eps_rel > 0.0,
            "a tolerance in [0, 1), not both 0",
        )?;
        check(
            "solver.osqp.max_iter",
            f64::from(o.max_iter),
            (1..=1_000_000).contains(&o.max_iter),
            "1 to 1000000 iterations",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_changes_only_what_it_names() {
        let s: SolverSettings =
            toml::from_str("[goldfarb-idnani]\nmax_iter = 50\n[osqp]\neps_abs = 1e-7").unwrap();
        let d = SolverSettings::default();
        assert_eq!(s.goldfarb_idnani, d.goldfarb_idnani.max_iter(50));
        assert!(
            !s.goldfarb_idnani.residuals,
            "the control loop's default stays"
        );
        assert_eq!((s.osqp.eps_abs, s.osqp.eps_rel), (1e-7, d.osqp.eps_rel));
        assert_eq!(s.clarabel, d.clarabel);
        assert_eq!(toml::from_str::<SolverSettings>("").unwrap(), d);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = toml::from_str::<SolverSettings>("[clarabel]\ntoll = 1e-8").unwrap_err();
        assert!(
            e.to_string().contains("solver.clarabel") && e.to_string().contains("toll"),
            "{e}"
        );
        let e = toml::from_str::<SolverSettings>("[daqp]\neps = 1").unwrap_err();
        assert!(e.to_string().contains("daqp"), "{e}");
        let s: SolverSettings = toml::from_str("[clarabel]\ntol = 0.0").unwrap();
        assert_eq!(s.validate().unwrap_err().field, "solver.clarabel.tol");
        SolverSettings::default().validate().unwrap();
    }
}
