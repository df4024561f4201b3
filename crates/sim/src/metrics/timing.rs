//! Compute time of the control steps of a trial (wall clock: kept out of the metrics' CSV).

use hdrhistogram::Histogram;
use ivf_results::row::StepTiming;

/// Step times (ns) in a histogram allocated at set-up, so recording does not allocate.
#[derive(Clone, Debug)]
pub struct StepTimes {
    hist: Histogram<u64>,
}

impl Default for StepTimes {
    fn default() -> Self {
        Self {
            hist: ivf_results::stats::new_histogram(),
        }
    }
}

impl StepTimes {
    /// One timed step (ns).
    pub fn push(&mut self, ns: u64) {
        self.hist.saturating_record(ns.max(1));
    }
    /// The summary over `steps` control steps.
    pub fn summary(&self, steps: usize) -> StepTiming {
        let h = &self.hist;
        StepTiming {
            step_time_mean_us: h.mean() * 1e-3,
            step_time_p50_us: h.value_at_quantile(0.5) as f64 * 1e-3,
            step_time_p99_us: h.value_at_quantile(0.99) as f64 * 1e-3,
            step_time_max_us: h.max() as f64 * 1e-3,
            steps,
        }
    }
}
