//! What a trial records beside its metrics: the TCP path, sampled for figures, and on request
//! the per-step trajectory. Both are allocated at set-up.

use ivf_kinematics::Frame;
use ivf_results::row::{TrajectoryRow, PATH_SAMPLE_S};
use nalgebra::Vector3;

/// What a trial records beside its metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Record {
    /// The metrics only.
    Metrics,
    /// The metrics and the per-step trajectory.
    Trajectory,
}

/// The recorder of one trial.
#[derive(Clone, Debug)]
pub struct Recorder {
    record: Record,
    path_every: usize,
    trajectory: Vec<TrajectoryRow>,
    tcp_path: Vec<[f64; 3]>,
}

impl Recorder {
    /// A recorder for up to `max_steps` steps of `dt` (s).
    pub fn new(record: Record, max_steps: usize, dt: f64) -> Self {
        let path_every = ((PATH_SAMPLE_S / dt).round() as usize).max(1);
        Self {
            record,
            path_every,
            trajectory: Vec::with_capacity(if record == Record::Trajectory {
                max_steps + 1
            } else {
                0
            }),
            tcp_path: Vec::with_capacity(max_steps / path_every + 2),
        }
    }

    /// Step `k` at TCP `tcp`; `row` is built only when the trajectory is recorded.
    pub fn push(&mut self, k: usize, tcp: &Frame, row: impl FnOnce() -> TrajectoryRow) {
        if k.is_multiple_of(self.path_every) {
            self.tcp_path.push(tcp.translation.into());
        }
        if self.record == Record::Trajectory {
            self.trajectory.push(row());
        }
    }

    /// The trajectory (empty unless recorded) and the TCP path, ending at `last` (the final
    /// TCP position).
    pub fn finish(mut self, last: &Vector3<f64>) -> (Vec<TrajectoryRow>, Vec<[f64; 3]>) {
        self.tcp_path.push((*last).into());
        (self.trajectory, self.tcp_path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_is_sampled_every_period_and_ends_at_the_final_pose() {
        let mut r = Recorder::new(Record::Metrics, 100, 0.01);
        for k in 0..7 {
            let tcp = Frame {
                translation: Vector3::new(k as f64, 0.0, 0.0),
                rotation: nalgebra::Matrix3::identity(),
            };
            r.push(k, &tcp, || unreachable!("metrics only: no row is built"));
        }
        let (traj, path) = r.finish(&Vector3::new(9.0, 0.0, 0.0));
        assert!(traj.is_empty());
        // Every 2 steps at 10 ms (PATH_SAMPLE_S = 20 ms), plus the final pose.
        let xs: Vec<f64> = path.iter().map(|p| p[0]).collect();
        assert_eq!(xs, [0.0, 2.0, 4.0, 6.0, 9.0]);
    }
}
