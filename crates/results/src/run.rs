//! An experiment's folder, written by one type and read back by one: the rows (`trials.csv`),
//! their compute times (`timing.csv`), the beta profiles (`profiles.csv`), the sampled TCP paths
//! (`paths.csv`), the trajectories on request (`trajectories/`), the summary (`summary.txt`,
//! `summary.json`) and the manifest ([`ExperimentDetails`]). `ivf experiment` writes it with
//! [`Standalone`] as its origin, a sweep cell with [`SweepCell`]; the figures and the sweep's
//! merge read it through [`ExperimentFolder`], which checks every listed file's SHA-256.

use crate::design::Design;
use crate::manifest::{Details, FileRows, Manifest};
use crate::output::{csv_error, digest, write_csv, OutputDir};
use crate::report::{self, HeldWarning};
use crate::row::{TrajectoryRow, TrialRow};
use crate::rows::{Geometry, PathRow, ProfileRow, TimingRow};
use crate::summary::{Summary, SUMMARY_JSON};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One row per trial.
pub const TRIALS_CSV: &str = "trials.csv";
/// Compute time per trial (wall clock: apart from the reproducible rows).
pub const TIMING_CSV: &str = "timing.csv";
/// beta along progress, per trial.
pub const PROFILES_CSV: &str = "profiles.csv";
/// Sampled TCP paths of the first trials.
pub const PATHS_CSV: &str = "paths.csv";
/// The summary tables as text.
pub const SUMMARY_TXT: &str = "summary.txt";
/// The folder of the per-step trajectories.
pub const TRAJECTORIES: &str = "trajectories";

/// The origin of a folder `ivf experiment` wrote: nothing beyond the experiment.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Standalone {}

/// The SLURM ids of the process that ran a cell, when it ran as a SLURM job.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmIds {
    /// `SLURM_JOB_ID`.
    pub job_id: String,
    /// `SLURM_ARRAY_JOB_ID`.
    pub array_job_id: Option<String>,
    /// `SLURM_ARRAY_TASK_ID`.
    pub array_task_id: Option<String>,
    /// `SLURMD_NODENAME`.
    pub node: Option<String>,
}

impl SlurmIds {
    /// This process's, when it runs as a SLURM job.
    pub fn of_this_process() -> Option<Self> {
        let var = |k: &str| std::env::var(k).ok();
        Some(SlurmIds {
            job_id: var("SLURM_JOB_ID")?,
            array_job_id: var("SLURM_ARRAY_JOB_ID"),
            array_task_id: var("SLURM_ARRAY_TASK_ID"),
            node: var("SLURMD_NODENAME"),
        })
    }
}

/// The origin of a sweep cell's folder: which cell of which grid, and where it ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepCell {
    /// The cell's id (16 hex digits).
    pub cell: String,
    /// Its index in the plan.
    pub index: usize,
    /// The sweep's factors (dotted keys).
    pub factors: Vec<String>,
    /// The cell's level of each factor, as written in the sweep file.
    pub levels: Vec<String>,
    /// The shard that ran it (`I/N`).
    pub shard: String,
    /// The host it ran on.
    pub host: String,
    /// That host's CPU model.
    pub cpu: String,
    /// Threads of the run.
    pub threads: usize,
    /// The SLURM job, if it ran as one.
    pub slurm: Option<SlurmIds>,
    /// Compute time of the cell (s).
    pub wall_time_s: f64,
}

/// What an experiment folder's manifest records beside the head and the listing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentDetails<O> {
    /// The experiment's name.
    pub experiment_name: String,
    /// Its seed.
    pub seed: u64,
    /// Subjects.
    pub subjects: usize,
    /// Trials per subject and scheme.
    pub trials: usize,
    /// The IK back-end of every trial.
    pub backend: String,
    /// The arm.
    pub robot: String,
    /// The fixture, for the path figure.
    pub geometry: Geometry,
    /// The data files with their rows.
    pub files: Vec<FileRows>,
    /// The experiment as run (TOML, every default written out): rerunning it reproduces the rows.
    pub experiment: String,
    /// Schemes held on too many steps.
    pub warnings: Vec<HeldWarning>,
    /// The safety limits the experiment lifted.
    pub safety_opt_outs: Vec<String>,
    /// Where the folder came from.
    #[serde(flatten)]
    pub origin: O,
}

impl Details for ExperimentDetails<Standalone> {
    const SCHEMA: &'static str = "ivf-experiment/1";
}

impl Details for ExperimentDetails<SweepCell> {
    const SCHEMA: &'static str = "ivf-sweep-cell/1";
}

/// What a run is besides its rows: the facts the manifest records.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFacts {
    /// The IK back-end.
    pub backend: String,
    /// The arm.
    pub robot: String,
    /// The fixture.
    pub geometry: Geometry,
    /// The experiment as run (TOML).
    pub experiment: String,
    /// The safety limits it lifted.
    pub safety_opt_outs: Vec<String>,
}

/// One experiment run, ready to be written into its folder.
#[derive(Clone, Debug)]
pub struct ExperimentRun<'a> {
    /// The experiment's design (for the summary).
    pub design: Design,
    /// Its rows.
    pub rows: &'a [TrialRow],
    /// The beta profiles.
    pub profiles: &'a [ProfileRow],
    /// The sampled paths.
    pub paths: &'a [PathRow],
    /// The recorded trajectories: file name (in `trajectories/`) and steps.
    pub trajectories: Vec<(String, &'a [TrajectoryRow])>,
}

/// What writing a run gave: the summary text and the warnings it printed.
#[derive(Clone, Debug)]
pub struct Written {
    /// `summary.txt`'s text.
    pub summary: String,
    /// The held-step warnings.
    pub warnings: Vec<HeldWarning>,
}

/// A trajectory as CSV (the csv crate does not flatten arrays with headers).
fn trajectory_csv(path: &Path, steps: &[TrajectoryRow]) -> Result<()> {
    let err = csv_error(path);
    let mut w = csv::Writer::from_path(path).map_err(&err)?;
    w.write_record(crate::rows::trajectory_header())
        .map_err(&err)?;
    for s in steps {
        w.write_record(
            crate::rows::trajectory_record(s)
                .iter()
                .map(|x| x.to_string()),
        )
        .map_err(&err)?;
    }
    w.flush().map_err(|e| Error::io("write", path, e))
}

impl ExperimentRun<'_> {
    /// Write the run into `dir` (claimed beforehand) and finish it whole, with `facts` and
    /// `origin` in its manifest.
    pub fn write<O>(&self, dir: OutputDir, facts: RunFacts, origin: O) -> Result<Written>
    where
        ExperimentDetails<O>: Details,
    {
        let rows = self.rows;
        dir.write_with(TRIALS_CSV, |p| write_csv(p, rows))?;
        dir.write_with(TIMING_CSV, |p| {
            write_csv(p, rows.iter().map(TimingRow::from))
        })?;
        dir.write_with(PROFILES_CSV, |p| write_csv(p, self.profiles))?;
        dir.write_with(PATHS_CSV, |p| write_csv(p, self.paths))?;
        let mut files = vec![
            FileRows::new(TRIALS_CSV, rows.len()),
            FileRows::new(TIMING_CSV, rows.len()),
            FileRows::new(PROFILES_CSV, self.profiles.len()),
            FileRows::new(PATHS_CSV, self.paths.len()),
        ];
        if !self.trajectories.is_empty() {
            let folder = dir.create_dir(TRAJECTORIES)?;
            for (name, steps) in &self.trajectories {
                trajectory_csv(&folder.join(name), steps)?;
                files.push(FileRows::new(format!("{TRAJECTORIES}/{name}"), steps.len()));
            }
        }
        let summary = report::summary(&self.design, rows);
        dir.write(SUMMARY_TXT, &summary)?;
        dir.write(SUMMARY_JSON, Summary::of(&self.design, rows).to_json())?;
        let warnings = report::held_warnings(rows);
        let d = &self.design;
        dir.finish_with(&ExperimentDetails {
            experiment_name: d.name.clone(),
            seed: d.seed,
            subjects: d.subjects,
            trials: d.trials,
            backend: facts.backend,
            robot: facts.robot,
            geometry: facts.geometry,
            files,
            experiment: facts.experiment,
            warnings: warnings.clone(),
            safety_opt_outs: facts.safety_opt_outs,
            origin,
        })?;
        Ok(Written { summary, warnings })
    }
}

/// An experiment folder read back: its manifest, every listed file checked against its size
/// and SHA-256.
#[derive(Clone, Debug)]
pub struct ExperimentFolder<O> {
    /// The folder.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest<ExperimentDetails<O>>,
}

impl<O> ExperimentFolder<O>
where
    ExperimentDetails<O>: Details,
{
    /// Open the experiment folder `dir`: its manifest typed, its files as listed. The error
    /// names the first file that is missing or changed.
    pub fn open(dir: &Path) -> Result<Self> {
        let manifest = Manifest::<ExperimentDetails<O>>::read(dir)?;
        for f in &manifest.listing {
            let p = dir.join(&f.path);
            let (bytes, sha) = digest(&p).map_err(|e| {
                Error::input(format!(
                    "{}: listed in its manifest, unreadable: {e}",
                    p.display()
                ))
            })?;
            if (bytes, sha.as_str()) != (f.bytes, f.sha256.as_str()) {
                return Err(Error::input(format!(
                    "{}: changed since its manifest was written (size or SHA-256 differ); rerun the experiment",
                    p.display()
                )));
            }
        }
        Ok(ExperimentFolder {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// The path of `file`, a file of the folder its manifest lists (and so was checked).
    pub fn file(&self, file: &str) -> Result<PathBuf> {
        if self.manifest.listing.iter().any(|f| f.path == file) {
            Ok(self.dir.join(file))
        } else {
            Err(Error::input(format!(
                "{}: its manifest lists no {file}; rerun the experiment",
                self.dir.display()
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::{design, metrics};
    use crate::output::OutputOptions;
    use ivf_control::Scheme;

    fn facts() -> RunFacts {
        RunFacts {
            backend: "classical".into(),
            robot: "arm".into(),
            geometry: Geometry {
                start: [0.0; 3],
                target: [0.1, 0.0, 0.0],
                target_rotation_vector: [0.0; 3],
                cone_half_angle_deg: 30.0,
            },
            experiment: "name = \"made-up\"\n".into(),
            safety_opt_outs: vec![],
        }
    }

    #[test]
    fn a_run_is_written_whole_and_read_back_checked() {
        let root = std::env::temp_dir().join(format!("ivf-results-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let dir = root.join("made-up");
        let rows = [metrics(Scheme::Ivf, 10.0), metrics(Scheme::Svf, 12.0)];
        let steps = [TrajectoryRow {
            t: 0.0,
            q: [0.0; 7],
            p: [0.0; 3],
            r: [0.0; 3],
            f: [0.0; 3],
            tau: [0.0; 3],
            v: [0.0; 3],
            omega: [0.0; 3],
            beta_deg: f64::NAN,
            cone_radius: 0.0,
            dist_axis: 0.0,
        }];
        let run = ExperimentRun {
            design: design(&[Scheme::Ivf, Scheme::Svf]),
            rows: &rows,
            profiles: &[],
            paths: &[],
            trajectories: vec![("ivf_s00_t00.csv".into(), &steps[..])],
        };
        let out = OutputDir::create(&dir, &OutputOptions::new("experiment", false)).unwrap();
        let w = run.write(out, facts(), Standalone {}).unwrap();
        assert!(w.summary.contains("made-up") && w.warnings.is_empty());
        let f = ExperimentFolder::<Standalone>::open(&dir).unwrap();
        let m = &f.manifest;
        assert_eq!(m.head.schema, "ivf-experiment/1");
        assert_eq!((m.details.subjects, m.details.seed), (2, 7));
        assert_eq!(m.details.files[0], FileRows::new(TRIALS_CSV, 2));
        assert_eq!(m.details.files[4].file, "trajectories/ivf_s00_t00.csv");
        let summary = std::fs::read_to_string(f.file(SUMMARY_JSON).unwrap()).unwrap();
        assert_eq!(Summary::from_json(&summary).unwrap().schemes.len(), 2);
        assert!(f.file("nope.csv").is_err());
        // A cell's reader refuses an experiment's folder, and a changed file is named.
        let e = ExperimentFolder::<SweepCell>::open(&dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ivf-sweep-cell/1"), "{e}");
        std::fs::write(dir.join(PATHS_CSV), "scheme\n").unwrap();
        let e = ExperimentFolder::<Standalone>::open(&dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains("paths.csv") && e.contains("changed"), "{e}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
