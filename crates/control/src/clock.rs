//! The control loop's clock: the CPU's time-stamp counter through `quanta`, calibrated once per
//! process against the OS monotonic clock (on a CPU without an invariant TSC, the OS clock
//! itself). A pair of readings costs about 25 ns of wall time on the project's 2-core VM against
//! about 65 for `Instant::now` and `elapsed` (the vDSO's ordered counter read and conversion), and
//! a simulated step reads the clock four times (the FK's pair and the controller's own).

/// A clock for step times: readings, and the nanoseconds between two of them.
#[derive(Clone, Debug)]
pub struct StepClock(quanta::Clock);

/// One reading of a [`StepClock`], in counter ticks: only [`StepClock::nanos_since`] gives it
/// meaning.
#[derive(Clone, Copy, Debug)]
pub struct Reading(u64);

impl Default for StepClock {
    fn default() -> Self {
        Self::new()
    }
}

impl StepClock {
    /// The clock. The first one in a process calibrates the counter (busy, until its error is
    /// below 10 ns or for at most 200 ms; a whole `ivf step` run takes under 10 ms here, with
    /// the machine loaded); later ones copy that calibration.
    pub fn new() -> Self {
        Self(quanta::Clock::new())
    }

    /// The current reading.
    #[inline]
    pub fn now(&self) -> Reading {
        Reading(self.0.raw())
    }

    /// Nanoseconds from `start` to now (0 if the counter did not advance).
    #[inline]
    pub fn nanos_since(&self, start: Reading) -> u64 {
        self.0.delta_as_nanos(start.0, self.0.raw())
    }

    /// Cost of one pair of readings (ns), the overhead inside every timed step: the median of
    /// 10001 back-to-back pairs.
    pub fn pair_cost_ns(&self) -> f64 {
        let mut v: Vec<u64> = (0..10001)
            .map(|_| {
                let t = self.now();
                self.nanos_since(t)
            })
            .collect();
        v.sort_unstable();
        v[v.len() / 2] as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// Around one sleep, the step clock's interval lies between the sleep and the monotonic
    /// clock's interval that encloses it (1 % for the calibration). Load can only lengthen the
    /// enclosing interval, so the test does not depend on the machine being idle.
    #[test]
    fn measures_what_the_monotonic_clock_measures() {
        let clock = StepClock::new();
        let sleep = Duration::from_millis(20);
        let outer = Instant::now();
        let start = clock.now();
        std::thread::sleep(sleep);
        let ns = clock.nanos_since(start) as f64;
        let enclosing = outer.elapsed().as_nanos() as f64;
        assert!(ns >= 0.99 * sleep.as_nanos() as f64, "{ns} ns < {sleep:?}");
        assert!(ns <= 1.01 * enclosing, "{ns} ns > enclosing {enclosing} ns");
    }

    #[test]
    fn pair_cost_is_small_and_positive() {
        let c = StepClock::new().pair_cost_ns();
        // Not a speed target: a reading pair above 0.1 ms would mean a broken clock.
        assert!((0.0..1e5).contains(&c), "{c}");
    }
}
