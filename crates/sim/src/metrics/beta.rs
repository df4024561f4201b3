//! beta along a trial (eq. 8): at the start, over the last 10 % of the path, over the approach,
//! and as a profile over normalised progress (the paper's Fig. 9, per trial).

use ivf_results::row::{APPROACH_EXCLUDE_M, PROFILE_BINS};

/// beta per step, recorded with the path length so far and the distance to the target; the
/// summaries are computed at the end (no allocation after set-up).
#[derive(Clone, Debug)]
pub struct BetaTrack {
    /// beta at the start (deg; NaN where undefined).
    pub initial_deg: f64,
    dist0: f64,
    records: Vec<(f64, f64, f64)>,
}

/// The summaries of a [`BetaTrack`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaSummary {
    /// beta at the start (deg).
    pub initial_deg: f64,
    /// Mean and standard deviation over the steps of the last 10 % of the path (deg).
    pub last10: (f64, f64),
    /// The approach metric.
    pub approach: ApproachBeta,
    /// Mean beta per progress bin (deg).
    pub profile: [f64; PROFILE_BINS],
}

impl BetaTrack {
    /// A track of up to `capacity` steps from `dist0` (m) to the target, starting at
    /// `initial_deg`.
    pub fn new(initial_deg: f64, dist0: f64, capacity: usize) -> Self {
        Self {
            initial_deg,
            dist0,
            records: Vec::with_capacity(capacity),
        }
    }

    /// One step: beta (deg; NaN where undefined) at distance `dist` (m) from the target, with
    /// `path` (m) travelled so far.
    pub fn push(&mut self, path: f64, dist: f64, beta_deg: f64) {
        self.records.push((path, dist, beta_deg));
    }

    /// The summaries, with `path` the trial's total path length (m).
    pub fn summary(&self, path: f64) -> BetaSummary {
        // Two passes over the record instead of collecting: no allocation.
        let last = || {
            self.records
                .iter()
                .filter(|(s, _, b)| *s >= 0.9 * path && b.is_finite())
                .map(|(_, _, b)| *b)
        };
        BetaSummary {
            initial_deg: self.initial_deg,
            last10: ivf_results::stats::mean_sd(last),
            approach: approach_beta(&self.records, self.dist0),
            profile: beta_profile(&self.records, self.dist0),
        }
    }
}

/// Mean beta per progress bin from per-step `(path, distance to target, beta in deg)` records:
/// the mean of the steps whose progress `1 - dist/dist0` falls in bin `k` of [`PROFILE_BINS`]
/// equal bins of [0, 1] (NaN where none did, or beta was undefined in all of them). Steps within
/// [`APPROACH_EXCLUDE_M`] of the target are left out, as in the approach metric.
pub fn beta_profile(records: &[(f64, f64, f64)], dist0: f64) -> [f64; PROFILE_BINS] {
    let (mut sum, mut n) = ([0.0; PROFILE_BINS], [0u32; PROFILE_BINS]);
    for &(_, dist, beta) in records {
        let progress = 1.0 - dist / dist0;
        if beta.is_finite() && (0.0..=1.0).contains(&progress) && dist >= APPROACH_EXCLUDE_M {
            let k = ((progress * PROFILE_BINS as f64) as usize).min(PROFILE_BINS - 1);
            sum[k] += beta;
            n[k] += 1;
        }
    }
    std::array::from_fn(|k| {
        if n[k] > 0 {
            sum[k] / n[k] as f64
        } else {
            f64::NAN
        }
    })
}

/// beta over the approach: samples with normalised progress in [0.9, 1), farther than
/// [`APPROACH_EXCLUDE_M`] from the target, each weighted by the progress made in its step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachBeta {
    /// Progress-weighted mean (deg; NaN without samples).
    pub mean_deg: f64,
    /// Progress-weighted mean of `|90 - beta|` (deg).
    pub abs_dev_deg: f64,
    /// Window samples left out.
    pub excluded: u64,
}

/// The approach metric from per-step `(path, distance to target, beta in deg)` records.
pub fn approach_beta(records: &[(f64, f64, f64)], dist0: f64) -> ApproachBeta {
    let (mut w_sum, mut b_sum, mut d_sum, mut excluded) = (0.0, 0.0, 0.0, 0u64);
    let mut prev = 0.0f64;
    for &(_, dist, beta) in records {
        let progress = 1.0 - dist / dist0;
        let gained = (progress - prev).max(0.0);
        prev = progress;
        if !(0.9..1.0).contains(&progress) {
            continue;
        }
        if dist < APPROACH_EXCLUDE_M || !beta.is_finite() {
            excluded += 1;
            continue;
        }
        w_sum += gained;
        b_sum += gained * beta;
        d_sum += gained * (90.0 - beta).abs();
    }
    if w_sum > 0.0 {
        ApproachBeta {
            mean_deg: b_sum / w_sum,
            abs_dev_deg: d_sum / w_sum,
            excluded,
        }
    } else {
        ApproachBeta {
            mean_deg: f64::NAN,
            abs_dev_deg: f64::NAN,
            excluded,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_profile_bins_by_progress_and_skips_undefined() {
        // dist0 = 1: progress 0.01 -> bin 0, 0.5 -> bin 10, 0.97 and 0.99 -> bin 19.
        let r = [
            (0.0, 0.99, 10.0),
            (0.0, 0.99, 20.0),
            (0.0, 0.5, 70.0),
            (0.0, 0.5, f64::NAN),
            (0.0, 0.03, 80.0),
            (0.0, 0.01, 84.0),
            (0.0, 0.004, 90.0), // within 5 mm of the target: left out
            (0.0, 1.2, 5.0),    // moved away: progress < 0, left out
        ];
        let p = beta_profile(&r, 1.0);
        assert_eq!(p[0], 15.0);
        assert_eq!(p[10], 70.0);
        assert_eq!(p[19], 82.0);
        assert!(p[1].is_nan() && p[18].is_nan());
    }

    #[test]
    fn the_approach_window_weights_by_progress_and_excludes_the_final_zone() {
        // dist0 = 1 m: progress 0.9 at 0.1 m. A dwell at 0.05 m with beta 0 adds no weight; the
        // final 5 mm are excluded; 60 and 120 deg average to 90 with a deviation of 30.
        let r = [
            (0.0, 0.5, 10.0),   // before the window
            (0.0, 0.08, 60.0),  // enters the window: gained 0.42, but progress 0.92 counts
            (0.0, 0.08, 0.0),   // dwell: weight 0
            (0.0, 0.06, 120.0), // gained 0.02
            (0.0, 0.004, 45.0), // final zone: excluded
            (0.0, 0.03, f64::NAN),
        ];
        let a = approach_beta(&r, 1.0);
        let w = (0.42, 0.02);
        let mean = (w.0 * 60.0 + w.1 * 120.0) / (w.0 + w.1);
        assert!((a.mean_deg - mean).abs() < 1e-9, "{a:?}");
        assert!((a.abs_dev_deg - 30.0).abs() < 1e-9, "{a:?}");
        assert_eq!(a.excluded, 2);
        assert!(approach_beta(&r[..1], 1.0).mean_deg.is_nan());
    }

    #[test]
    fn the_last_tenth_of_the_path_is_the_steps_beyond_nine_tenths() {
        let mut t = BetaTrack::new(30.0, 1.0, 8);
        for (path, beta) in [
            (0.1, 10.0),
            (0.85, 20.0),
            (0.9, 80.0),
            (0.95, f64::NAN),
            (1.0, 84.0),
        ] {
            t.push(path, 1.0 - path, beta);
        }
        let s = t.summary(1.0);
        assert_eq!(s.initial_deg, 30.0);
        assert_eq!(s.last10.0, 82.0);
        assert!((s.last10.1 - 8f64.sqrt()).abs() < 1e-12);
    }
}
