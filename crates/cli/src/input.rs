//! Parsing and checking of command-line numbers, with errors that name the offending value.

use ivf_kinematics::{Robot7, Q7};
use ivf_results::Error;
use std::path::Path;

/// Parse `text` as exactly `N` comma-separated finite numbers for option `--opt`;
/// `names` names each entry in errors.
pub fn parse_list<const N: usize>(
    opt: &str,
    text: &str,
    names: &[&str; N],
) -> Result<[f64; N], Error> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(Error::input(format!(
            "--{opt} has {} values ({text:?}), expected {N}: {}",
            parts.len(),
            names.join(",")
        )));
    }
    let mut out = [0.0; N];
    for (i, p) in parts.iter().enumerate() {
        let v: f64 = p
            .parse()
            .map_err(|_| Error::input(format!("--{opt}: {} = {p:?} is not a number", names[i])))?;
        if !v.is_finite() {
            return Err(Error::input(format!(
                "--{opt}: {} = {p} is not finite, expected a finite number",
                names[i]
            )));
        }
        out[i] = v;
    }
    Ok(out)
}

/// The robot options shared by every command that takes a robot.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RobotArgs {
    /// Robot file: `.toml` (modified DH) or `.urdf`; default: the KUKA LBR Med 7 R800 preset.
    #[arg(long)]
    pub robot: Option<std::path::PathBuf>,
    /// URDF only: the base link (default: the root link).
    #[arg(long, requires = "robot")]
    pub base: Option<String>,
    /// URDF only: the tip link, the TCP (default: the single leaf below the base).
    #[arg(long, requires = "robot")]
    pub tip: Option<String>,
}

impl RobotArgs {
    /// The robot these options name.
    pub fn load(&self) -> Result<Robot7, Error> {
        load_robot(self.robot.as_deref(), &self.chain())
    }

    /// The URDF chain named by `--base` and `--tip`.
    pub fn chain(&self) -> ivf_kinematics::UrdfChain {
        ivf_kinematics::UrdfChain {
            base: self.base.clone(),
            tip: self.tip.clone(),
        }
    }
}

/// The robot: the KUKA preset or a robot file (`.toml` or `.urdf`).
pub fn load_robot(path: Option<&Path>, chain: &ivf_kinematics::UrdfChain) -> Result<Robot7, Error> {
    match path {
        None => Ok(ivf_kinematics::kuka_lbr_med7_r800()),
        Some(p) => Ok(Robot7::from_path(p, chain)?),
    }
}

/// Joint positions from `--q`, checked against the robot's limits unless `allow_outside`.
pub fn parse_q(text: &str, robot: &Robot7, allow_outside: bool) -> Result<Q7, Error> {
    let q = Q7::from(parse_list(
        "q",
        text,
        &["q1", "q2", "q3", "q4", "q5", "q6", "q7"],
    )?);
    if !allow_outside {
        robot.check_limits(&q).map_err(|e| {
            Error::input(format!(
                "--q: {e} (pass --allow-outside-limits to override)"
            ))
        })?;
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_value() {
        let kuka = ivf_kinematics::kuka_lbr_med7_r800();
        let e = parse_q("0,0,0", &kuka, false).unwrap_err().to_string();
        assert!(e.contains("3 values") && e.contains("expected 7"), "{e}");
        let e = parse_q("0,0,x,0,0,0,0", &kuka, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("q3") && e.contains("\"x\""), "{e}");
        let e = parse_q("0,0,0,NaN,0,0,0", &kuka, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("q4") && e.contains("finite"), "{e}");
        let e = parse_q("0,0,0,0,0,2.5,0", &kuka, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("A6") && e.contains("2.5") && e.contains("120"),
            "{e}"
        );
        assert!(parse_q("0,0,0,0,0,2.5,0", &kuka, true).is_ok());
    }
}

/// The command-line parser of an option enum of the library crates (strum names): its names
/// are the possible values `--help` lists.
pub fn choice<T>() -> impl clap::builder::TypedValueParser<Value = T>
where
    T: ivf_guidance::options::OptionEnum + Clone + Send + Sync,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(T::VARIANTS.iter().map(|v| v.option_name())).try_map(
        |s| {
            s.parse::<T>()
                .map_err(|_| format!("{s:?} is not one of the listed values"))
        },
    )
}

/// The command-line parser of `--backend`: the names of [`Backend::ALL`].
///
/// [`Backend::ALL`]: ivf_control::Backend::ALL
pub fn backend() -> impl clap::builder::TypedValueParser<Value = ivf_control::Backend> {
    use clap::builder::{PossibleValue, TypedValueParser};
    use ivf_control::Backend;
    let values = Backend::ALL
        .into_iter()
        .map(|b| PossibleValue::new(b.name()).help(b.description()));
    clap::builder::PossibleValuesParser::new(values)
        .try_map(|s| s.parse::<Backend>().map_err(|e| e.to_string()))
}

/// On or off, for a setting a command-line option overrides in either direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

impl Switch {
    /// As a bool.
    pub fn is_on(self) -> bool {
        self == Switch::On
    }
}
