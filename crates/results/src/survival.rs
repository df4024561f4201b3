//! Times with time-outs: a trial that timed out has a right-censored time (the operator had not
//! arrived when it ended), so its time is a lower bound, not an observation. The Kaplan-Meier
//! estimate of the share still under way at each time gives a median and a restricted mean that
//! use the censored trials for what they say and no more.

/// A time to arrival, or a lower bound on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timed {
    /// Time (s).
    pub time: f64,
    /// Whether the trial ended by arrival (`false`: censored at `time`).
    pub arrived: bool,
}

/// The Kaplan-Meier estimate `S(t)`, the share of trials not yet arrived at time `t`: a step
/// function that drops at each arrival time.
#[derive(Clone, Debug, PartialEq)]
pub struct KaplanMeier {
    /// The distinct arrival times, increasing.
    pub times: Vec<f64>,
    /// `S` just after each of them.
    pub survival: Vec<f64>,
    /// Trials, arrived and censored.
    pub n: usize,
    /// Trials censored.
    pub censored: usize,
}

/// The estimate from finite times (others are left out). At a time shared by arrivals and
/// censorings the censored trials count as still at risk (the usual convention: a censoring
/// at `t` happened after the arrivals at `t`).
pub fn kaplan_meier(obs: &[Timed]) -> KaplanMeier {
    let mut v: Vec<Timed> = obs.iter().copied().filter(|o| o.time.is_finite()).collect();
    v.sort_by(|a, b| a.time.total_cmp(&b.time));
    let n = v.len();
    let censored = v.iter().filter(|o| !o.arrived).count();
    let (mut times, mut survival) = (Vec::new(), Vec::new());
    let (mut s, mut at_risk, mut i) = (1.0, n, 0);
    while i < v.len() {
        let t = v[i].time;
        let same = v[i..].iter().take_while(|o| o.time == t).count();
        let arrivals = v[i..i + same].iter().filter(|o| o.arrived).count();
        if arrivals > 0 {
            s *= 1.0 - arrivals as f64 / at_risk as f64;
            times.push(t);
            survival.push(s);
        }
        at_risk -= same;
        i += same;
    }
    KaplanMeier {
        times,
        survival,
        n,
        censored,
    }
}

impl KaplanMeier {
    /// `S(t)`.
    pub fn at(&self, t: f64) -> f64 {
        match self.times.iter().rposition(|&x| x <= t) {
            Some(k) => self.survival[k],
            None => 1.0,
        }
    }

    /// The median time: the first time at which `S` falls to 0.5 or below; `None` when it never
    /// does (more than half the trials were censored before arriving).
    pub fn median(&self) -> Option<f64> {
        self.survival
            .iter()
            .position(|&s| s <= 0.5)
            .map(|k| self.times[k])
    }

    /// The restricted mean time up to `tau`: the area under `S` on `[0, tau]`, the mean time of
    /// a trial whose time is capped at `tau`. With `tau` the time limit, a censored trial adds
    /// what it is known to have taken.
    pub fn restricted_mean(&self, tau: f64) -> f64 {
        let (mut area, mut last, mut s) = (0.0, 0.0, 1.0);
        for (&t, &after) in self.times.iter().zip(&self.survival) {
            if t >= tau {
                break;
            }
            area += s * (t - last);
            (last, s) = (t, after);
        }
        area + s * (tau - last).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(v: &[(f64, bool)]) -> Vec<Timed> {
        v.iter()
            .map(|&(time, arrived)| Timed { time, arrived })
            .collect()
    }

    /// Freireich et al.'s 6-MP group (remission weeks, `false` censored), the textbook example
    /// (Kleinbaum & Klein, "Survival Analysis", ch. 2).
    fn six_mp() -> Vec<Timed> {
        obs(&[
            (6.0, true),
            (6.0, true),
            (6.0, true),
            (6.0, false),
            (7.0, true),
            (9.0, false),
            (10.0, true),
            (10.0, false),
            (11.0, false),
            (13.0, true),
            (16.0, true),
            (17.0, false),
            (19.0, false),
            (20.0, false),
            (22.0, true),
            (23.0, true),
            (25.0, false),
            (32.0, false),
            (32.0, false),
            (34.0, false),
            (35.0, false),
        ])
    }

    #[test]
    fn the_textbook_estimate() {
        let km = kaplan_meier(&six_mp());
        assert_eq!(km.times, [6.0, 7.0, 10.0, 13.0, 16.0, 22.0, 23.0]);
        // 18/21, then x (1 - 1/17), (1 - 1/15), (1 - 1/12), (1 - 1/11), (1 - 1/7), (1 - 1/6).
        let mut s = 18.0 / 21.0;
        let mut want = vec![s];
        for r in [17.0, 15.0, 12.0, 11.0, 7.0, 6.0] {
            s *= 1.0 - 1.0 / r;
            want.push(s);
        }
        for (a, b) in km.survival.iter().zip(&want) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        // The published values to three decimals.
        let published = [0.857, 0.807, 0.753, 0.690, 0.627, 0.538, 0.448];
        for (a, b) in km.survival.iter().zip(published) {
            assert!((a - b).abs() < 5e-4, "{a} vs {b}");
        }
        assert_eq!((km.n, km.censored), (21, 12));
        assert_eq!(km.median(), Some(23.0));
        assert_eq!(km.at(5.0), 1.0);
        assert_eq!(km.at(6.0), km.survival[0]);
        assert_eq!(km.at(12.9), km.survival[2]);
        assert_eq!(km.at(40.0), km.survival[6]);
        // The area under the steps up to 35 weeks.
        let steps = [0.0, 6.0, 7.0, 10.0, 13.0, 16.0, 22.0, 23.0, 35.0];
        let mut area = 0.0;
        for k in 0..8 {
            let level = if k == 0 { 1.0 } else { want[k - 1] };
            area += level * (steps[k + 1] - steps[k]);
        }
        assert!((km.restricted_mean(35.0) - area).abs() < 1e-12);
        assert!((km.restricted_mean(6.5) - (6.0 + 0.5 * want[0])).abs() < 1e-12);
        assert_eq!(km.restricted_mean(3.0), 3.0);
    }

    #[test]
    fn without_censoring_it_is_the_empirical_distribution() {
        let v = obs(&[(3.0, true), (1.0, true), (2.0, true), (4.0, true)]);
        let km = kaplan_meier(&v);
        assert_eq!(km.survival, [0.75, 0.5, 0.25, 0.0]);
        assert_eq!(km.median(), Some(2.0));
        // Capped at the largest time, the restricted mean is the plain mean.
        assert!((km.restricted_mean(4.0) - 2.5).abs() < 1e-15);
    }

    #[test]
    fn mostly_censored_has_no_median() {
        let v = obs(&[(1.0, true), (60.0, false), (60.0, false), (f64::NAN, true)]);
        let km = kaplan_meier(&v);
        assert_eq!(km.n, 3);
        assert_eq!(km.median(), None);
        assert!((km.at(59.0) - 2.0 / 3.0).abs() < 1e-15);
        assert!((km.restricted_mean(60.0) - (1.0 + 59.0 * 2.0 / 3.0)).abs() < 1e-12);
        let none = kaplan_meier(&[]);
        assert_eq!((none.median(), none.restricted_mean(10.0)), (None, 10.0));
    }
}
