//! The workbench's figures (SVG, drawn with plotters: no system fonts needed; PNG through resvg
//! with the `png` feature) and one self-contained `report.html`, from what the other commands
//! wrote.
//!
//! One figure per file: `fig4b` (from the guidance code), `fig7` (exp1 boxes), `fig8` (exp2
//! paths), `fig9` (exp2 beta), `solvers` (performance profile), `latency` (percentile curves),
//! `forest-EXPERIMENT-K` (each claim's verdict levels, from `verdicts/tables/levels.csv`).
//! A missing input skips its figure with the command that makes it; a malformed one is an
//! error (exit 2) naming the file.

pub mod fig4b;
pub mod fig7;
pub mod fig8;
pub mod fig9;
pub mod figure_data;
pub mod forest;
pub mod html;
pub mod latency;
pub mod plot;
pub mod solvers;

use ivf_results::output::{OutputDir, MANIFEST};
use ivf_results::run::{
    ExperimentFolder, Standalone, PATHS_CSV, PROFILES_CSV, SUMMARY_TXT, TRIALS_CSV,
};
use ivf_results::Error;
use std::path::{Path, PathBuf};

/// A drawn figure.
pub struct Figure {
    /// File name (`fig7.svg`).
    pub file: String,
    /// Heading in the report.
    pub title: String,
    /// The SVG document.
    pub svg: String,
    /// What it shows and where its reference marks come from.
    pub caption: String,
}

impl Format {
    /// The format named `s` (`svg`, `png`).
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s {
            "svg" => Ok(Format::Svg),
            "png" => Ok(Format::Png),
            other => Err(Error::input(format!(
                "--format {other:?}: expected svg or png"
            ))),
        }
    }
}

/// Output format of the figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// SVG (vector; inlined in report.html).
    Svg,
    /// PNG, rasterised from the SVG with resvg (text needs a system font; without one the
    /// labels are missing and a warning says so).
    Png,
}

/// Everything found in the input folder.
pub struct Collected {
    /// Figures drawn.
    pub figures: Vec<Figure>,
    /// `(figure, why it was skipped)`.
    pub skipped: Vec<(String, String)>,
    /// Summary tables: `(title, preformatted text or CSV path)`.
    pub tables: Vec<html::Table>,
    /// Provenance of the inputs: `(file, manifest JSON)`.
    pub provenance: Vec<(String, serde_json::Value)>,
}

fn exists(p: &Path) -> bool {
    p.is_file()
}

/// Draw every figure whose inputs exist in `from`.
pub fn collect(from: &Path, exp1: &str, exp2: &str) -> Result<Collected, Error> {
    if !from.is_dir() {
        return Err(Error::input(format!(
            "--from {}: no such folder, expected the folder the other commands wrote into",
            from.display()
        )));
    }
    for (opt, name) in [("exp1", exp1), ("exp2", exp2)] {
        ivf_results::layout::check_name(name).map_err(|e| e.context(format!("--{opt}")))?;
    }
    let mut c = Collected {
        figures: vec![fig4b::draw()?],
        skipped: Vec::new(),
        tables: Vec::new(),
        provenance: Vec::new(),
    };
    let skip = |c: &mut Collected, fig: &str, need: &Path, cmd: &str| {
        c.skipped.push((
            fig.into(),
            format!("{} is missing; `{cmd}` writes it", need.display()),
        ))
    };
    // An experiment's files are read through its manifest only, each checked against the
    // SHA-256 it lists; a folder without one is an experiment not run.
    let open = |exp: &str| -> Result<Option<ExperimentFolder<Standalone>>, Error> {
        let d = from.join(exp);
        match d.join(MANIFEST).symlink_metadata() {
            Ok(_) => ExperimentFolder::open(&d).map(Some),
            Err(_) => Ok(None),
        }
    };
    let (run1, run2) = (open(exp1)?, open(exp2)?);
    let listed = |run: &Option<ExperimentFolder<Standalone>>, file: &str| {
        run.as_ref().and_then(|r| r.file(file).ok())
    };
    let rows1 = from.join(exp1).join(TRIALS_CSV);
    if let Some(p) = listed(&run1, TRIALS_CSV) {
        let rows: Vec<fig7::TrialRow> = figure_data::read_csv(&p)?;
        c.figures.push(fig7::draw(&rows)?);
    } else {
        skip(
            &mut c,
            "fig7.svg",
            &rows1,
            &format!("ivf experiment {exp1} --out {}", from.display()),
        );
    }
    let cmd2 = format!("ivf experiment {exp2} --out {}", from.display());
    let need = |file: &str| from.join(exp2).join(file);
    match (&run2, listed(&run2, PATHS_CSV)) {
        (Some(run), Some(paths)) => {
            let p: Vec<figure_data::PathRow> = figure_data::read_csv(&paths)?;
            c.figures
                .push(fig8::draw(&p, &run.manifest.details.geometry)?);
        }
        (None, _) => skip(&mut c, "fig8.svg", &need(MANIFEST), &cmd2),
        (_, None) => skip(&mut c, "fig8.svg", &need(PATHS_CSV), &cmd2),
    }
    match (listed(&run2, PROFILES_CSV), listed(&run2, TRIALS_CSV)) {
        (Some(profiles), Some(rows2)) => {
            let p: Vec<figure_data::ProfileRow> = figure_data::read_csv(&profiles)?;
            let r: Vec<fig7::TrialRow> = figure_data::read_csv(&rows2)?;
            c.figures.push(fig9::draw(&p, &r)?);
        }
        (None, _) => skip(&mut c, "fig9.svg", &need(PROFILES_CSV), &cmd2),
        (_, None) => skip(&mut c, "fig9.svg", &need(TRIALS_CSV), &cmd2),
    }
    // Rust rows, qpbenchmark's results of problems/ivf_testset.py, DAQP by its own timers.
    let solver_files: Vec<PathBuf> = [
        "bench_problems/results.csv",
        "qpbenchmark/ivf_testset.csv",
        "daqp_own_timers.csv",
    ]
    .iter()
    .map(|f| from.join(f))
    .filter(|p| exists(p))
    .collect();
    if solver_files.is_empty() {
        skip(
            &mut c,
            "solvers.svg",
            &from.join("bench_problems/results.csv"),
            "ivf bench-problems problems/ivf_reference --out results/bench_problems",
        );
    } else {
        let mut rows = Vec::new();
        for f in &solver_files {
            let mut more = figure_data::read_csv::<solvers::ResultRow>(f)?;
            if f.ends_with("daqp_own_timers.csv") {
                // Kept apart from qpbenchmark's daqp rows (wall time through qpsolvers).
                more.iter_mut()
                    .for_each(|r| r.solver = format!("{}_own_timers", r.solver));
            }
            rows.extend(more);
        }
        let names: Vec<String> = solver_files
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        c.figures.push(solvers::draw(&rows, &names.join(" and "))?);
    }
    let lat_dir = from.join("latency");
    let mut hgrm: Vec<PathBuf> = std::fs::read_dir(&lat_dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "hgrm"))
                .collect()
        })
        .unwrap_or_default();
    hgrm.sort();
    if hgrm.is_empty() {
        skip(
            &mut c,
            "latency.svg",
            &lat_dir.join("*.hgrm"),
            "ivf latency --out results/latency",
        );
    } else {
        let mut curves = Vec::new();
        for p in &hgrm {
            let name = p
                .file_stem()
                .map(|s| s.to_string_lossy().replace('_', " "))
                .unwrap_or_default();
            curves.push((name, latency::read_hgrm(p)?));
        }
        c.figures.push(latency::draw(&curves)?);
    }
    // The verdicts' levels, one forest plot per claim (`bash scripts/verdicts.sh` writes them).
    let verdicts = from.join("verdicts").join("tables");
    let levels = verdicts.join("levels.csv");
    if exists(&levels) && exists(&verdicts.join(MANIFEST)) {
        let rows: Vec<forest::LevelRow> = figure_data::read_csv(&levels)?;
        for claim in forest::claims(&rows) {
            c.figures.push(forest::draw(&claim)?);
        }
        c.provenance.push(html::manifest(&verdicts.join(MANIFEST))?);
    } else {
        skip(&mut c, "forest-*.svg", &levels, "bash scripts/verdicts.sh");
    }
    // Tables and provenance.
    for run in [&run1, &run2].into_iter().flatten() {
        if let Ok(s) = run.file(SUMMARY_TXT) {
            c.tables.push(html::Table::text(&s)?);
        }
        c.provenance.push(html::manifest(&run.dir.join(MANIFEST))?);
    }
    for csv in [
        lat_dir.join("latency.csv"),
        from.join("bench.csv"),
        from.join("solver_comparison.csv"),
    ] {
        if exists(&csv) {
            c.tables.push(html::Table::csv(&csv)?);
        }
    }
    let lm = lat_dir.join("manifest.json");
    if exists(&lm) {
        c.provenance.push(html::manifest(&lm)?);
    }
    Ok(c)
}

/// The figures of what the results folder `out` holds after experiments `names` ran (this
/// run's and any earlier ones: the two named, or the one named with the other paper
/// experiment), written into `dir` (claimed as `out/figures`); the line to print.
pub fn after_experiments(out: &Path, names: &[String], dir: OutputDir) -> Result<String, Error> {
    let (e1, e2) = match names {
        [a, b] => (a.clone(), b.clone()),
        [a] if a.starts_with("exp1") => (a.clone(), "exp2".into()),
        [a] => ("exp1".into(), a.clone()),
        _ => ("exp1".into(), "exp2".into()),
    };
    let figures = out.join("figures");
    let c = collect(out, &e1, &e2)?;
    write(&c, out, &figures, Format::Svg, dir)?;
    let drawn: Vec<&str> = c.figures.iter().map(|f| f.file.as_str()).collect();
    Ok(format!(
        "figures: {} ({}) and report.html\n",
        figures.display(),
        drawn.join(", ")
    ))
}

/// A figure left out of a report, and why.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Skipped {
    /// The figure's file.
    pub figure: String,
    /// What it lacked.
    pub why: String,
}

/// What a report folder's manifest records.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReportDetails {
    /// The results folder it was drawn from.
    pub from: String,
    /// The files written.
    pub files: Vec<String>,
    /// The figures left out.
    pub skipped: Vec<Skipped>,
}

impl ivf_results::manifest::Details for ReportDetails {
    const SCHEMA: &'static str = "ivf-report/1";
}

/// Write the figures and `report.html` into `out`, whole or not at all.
/// Returns the files written and any warnings.
pub fn write(
    c: &Collected,
    from: &Path,
    out: &Path,
    format: Format,
    dir: OutputDir,
) -> Result<(Vec<String>, Vec<String>), Error> {
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    for f in &c.figures {
        match format {
            Format::Svg => {
                dir.write(&f.file, &f.svg)?;
                files.push(f.file.to_string());
            }
            Format::Png => {
                let name = f.file.replace(".svg", ".png");
                let (png, text_drawn) = plot::rasterize(&f.svg)?;
                if !text_drawn && warnings.is_empty() {
                    warnings.push(
                        "no system font found: the PNG figures have no text (use --format svg)"
                            .to_string(),
                    );
                }
                dir.write(&name, png)?;
                files.push(name);
            }
        }
    }
    // Links from the report to the inputs, relative to the output folder.
    let html = html::page(c, from, out, format);
    dir.write("report.html", &html)?;
    files.push("report.html".into());
    dir.finish_with(&ReportDetails {
        from: from.display().to_string(),
        files: files.clone(),
        skipped: c
            .skipped
            .iter()
            .map(|(figure, why)| Skipped {
                figure: figure.clone(),
                why: why.clone(),
            })
            .collect(),
    })?;
    Ok((files, warnings))
}

#[cfg(test)]
mod tests {
    use super::fig7::TrialRow;
    use super::figure_data::{Geometry, PathRow, ProfileRow};
    use super::*;

    /// Well-formed SVG (usvg parses it), every expected text present, and a picture that is not
    /// blank: at least 1 % of the pixels are not white once rasterised by resvg.
    fn check(fig: &Figure, texts: &[&str]) {
        let tree = resvg::usvg::Tree::from_str(&fig.svg, &resvg::usvg::Options::default())
            .unwrap_or_else(|e| panic!("{}: not well-formed SVG: {e}", fig.file));
        for t in texts {
            assert!(fig.svg.contains(t), "{}: no text {t:?}", fig.file);
        }
        let size = tree.size().to_int_size();
        let mut px = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::default(),
            &mut px.as_mut(),
        );
        let inked = px
            .pixels()
            .iter()
            .filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255) && p.alpha() > 0)
            .count();
        let share = inked as f64 / px.pixels().len() as f64;
        assert!(
            share > 0.01,
            "{}: only {share:.4} of the pixels drawn",
            fig.file
        );
    }

    /// Elements of `tag` drawn in `color` (plotters writes colours as `#RRGGBB`).
    fn count(svg: &str, tag: &str, color: &str) -> usize {
        svg.match_indices(&format!("<{tag} "))
            .filter(|(i, _)| {
                let end = svg[*i..].find('>').unwrap() + i;
                svg[*i..end].contains(color)
            })
            .count()
    }

    const IVF: &str = "#1F77B4";
    const SVF: &str = "#FF7F0E";

    fn trials(schemes: &[&str], subjects: usize, trials: usize) -> Vec<TrialRow> {
        let mut out = Vec::new();
        for (i, s) in schemes.iter().enumerate() {
            for sub in 0..subjects {
                for t in 0..trials {
                    let k = (sub * trials + t) as f64;
                    out.push(TrialRow {
                        scheme: s.to_string(),
                        subject: sub,
                        trial: t,
                        time_s: 10.0 + k + i as f64,
                        position_error_mm: 0.1 * (k + 1.0),
                        orientation_error_deg: 0.5 + 0.1 * k,
                        beta_approach_mean_deg: 60.0 - 10.0 * i as f64 + k,
                    });
                }
            }
        }
        out
    }

    #[test]
    fn fig4b_has_both_curves_and_labels() {
        let f = fig4b::draw().unwrap();
        check(
            &f,
            &[
                "beta (deg)",
                "angular velocity (rad/s)",
                "omega_D = c [g] tau",
                "omega_nD",
            ],
        );
    }

    #[test]
    fn fig7_has_a_point_per_trial_and_the_paper_mark() {
        let rows = trials(&["ivf", "svf"], 2, 3);
        let f = fig7::draw(&rows).unwrap();
        check(
            &f,
            &[
                "completion time (s)",
                "final position error (mm)",
                "final orientation error (deg)",
                "I-VF",
                "S-VF",
                "paper: 1.5x I-VF",
            ],
        );
        // 6 trials per scheme in each of 3 panels.
        assert_eq!(count(&f.svg, "circle", IVF), 18);
        assert_eq!(count(&f.svg, "circle", SVF), 18);
    }

    #[test]
    fn fig8_draws_each_path_in_both_sections() {
        let g = Geometry {
            start: [0.0, 0.0, 0.5],
            target: [0.0, 0.5, 0.5],
            target_rotation_vector: [0.0, 0.0, 1.0],
            cone_half_angle_deg: 15.0,
        };
        let mut paths = Vec::new();
        for (scheme, subjects) in [("ivf", 3), ("vf", 2)] {
            for s in 0..subjects {
                for k in 0..=10 {
                    let u = k as f64 / 10.0;
                    paths.push(PathRow {
                        scheme: scheme.into(),
                        subject: s,
                        trial: 0,
                        t_s: u,
                        x: 0.02 * (u * 3.0).sin() * (s + 1) as f64,
                        y: 0.5 * u,
                        z: 0.5,
                    });
                }
            }
        }
        let f = fig8::draw(&paths, &g).unwrap();
        check(
            &f,
            &[
                "distance along the cone axis from the start (m)",
                "cone, phi = 15 deg",
                "I-VF",
                "VF",
                "target",
            ],
        );
        // 3 paths in 2 panels, plus one legend sample per panel.
        assert_eq!(count(&f.svg, "polyline", IVF), 3 * 2 + 2);
        assert_eq!(count(&f.svg, "polyline", "#2CA02C"), 2 * 2 + 2);
    }

    #[test]
    fn fig9_has_a_band_and_a_median_per_scheme() {
        let mut profiles = Vec::new();
        for (i, s) in ["ivf", "vf"].iter().enumerate() {
            for t in 0..4 {
                for k in 0..20 {
                    profiles.push(ProfileRow {
                        scheme: s.to_string(),
                        subject: 0,
                        trial: t,
                        progress_lo: k as f64 * 0.05,
                        progress_hi: (k + 1) as f64 * 0.05,
                        beta_deg: (k != 19).then_some(50.0 + 10.0 * i as f64 + t as f64),
                    });
                }
            }
        }
        let f = fig9::draw(&profiles, &trials(&["ivf", "vf"], 2, 2)).unwrap();
        check(
            &f,
            &[
                "normalised progress 1 - d/d0",
                "I-VF median, IQR band",
                "VF median, IQR band",
                "paper: I-VF 88.1",
            ],
        );
        assert_eq!(count(&f.svg, "polygon", IVF), 1);
        assert_eq!(count(&f.svg, "circle", IVF), 4);
    }

    #[test]
    fn solvers_and_latency_figures_have_a_curve_per_series() {
        let rows: Vec<solvers::ResultRow> = (0..6)
            .flat_map(|p| {
                ["goldfarb-idnani", "clarabel"]
                    .into_iter()
                    .enumerate()
                    .map(move |(i, s)| solvers::ResultRow {
                        problem: format!("fam{}/p{p}", p % 2),
                        solver: s.into(),
                        settings: "default".into(),
                        runtime: Some(1e-6 * (1.0 + i as f64 * 10.0 + p as f64)),
                        found: Some(true),
                        family: None,
                    })
            })
            .collect();
        let f = solvers::draw(&rows, "test rows").unwrap();
        check(
            &f,
            &[
                "share of problems solved within tau",
                "goldfarb-idnani",
                "clarabel",
                "fam0",
                "fam1",
            ],
        );
        let hgrm = "       Value     Percentile TotalCount 1/(1-Percentile)\n\n       1.0 0.0 1 1.0\n       1.2 0.5 50 2.0\n       3.0 0.99 99 100.0\n       9.0 0.99999 100 100000.0\n     20.0 1.0 100\n#[Mean = 1]\n";
        let dir = std::env::temp_dir().join(format!("ivf-report-hgrm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.hgrm");
        std::fs::write(&p, hgrm).unwrap();
        let curve = latency::read_hgrm(&p).unwrap();
        assert_eq!(curve.len(), 5);
        let f = latency::draw(&[
            ("backend a".into(), curve.clone()),
            ("backend b".into(), curve),
        ])
        .unwrap();
        check(
            &f,
            &[
                "step latency (us)",
                "backend a",
                "backend b",
                "1 ms control period",
            ],
        );
        std::fs::write(&p, "  1.0 0.5\n  x y\n").unwrap();
        let e = latency::read_hgrm(&p).unwrap_err().to_string();
        assert!(e.contains("a.hgrm") && e.contains("line 2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
