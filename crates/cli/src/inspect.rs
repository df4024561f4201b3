//! `ivf inspect`: everything the guidance layer computes at one state.

use crate::state::StateArgs;
use ivf_control::inspect::Inspection;
use ivf_results::Error;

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
    let report = Inspection::at(&s.robot, &s.guidance, &s.q, &s.kin, (&s.force, &s.torque))
        .map_err(|e| Error::input(e.to_string()))?;
    Ok(if args.json {
        serde_json::to_string(&report).expect("an inspection serialises")
    } else {
        report.text()
    })
}
