//! Statistics of the results, subjects as the unit: median and IQR, mean and sd (the trial
//! loop's own summaries use them too), the exact signed-rank test, the cluster (subject)
//! bootstrap and the intra-class correlation.

/// Median and interquartile range `(median, q1, q3)` of the finite values (linear
/// interpolation between order statistics; NaN when there are none).
pub fn median_iqr(values: &[f64]) -> (f64, f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p| quantile_sorted(&v, p);
    (q(0.5), q(0.25), q(0.75))
}

/// The `p`-quantile of values sorted ascending, by linear interpolation between order
/// statistics as [`median_iqr`] takes them (NaN when there are none): for a caller that sorts
/// its own buffer instead of letting `median_iqr` copy it.
pub fn quantile_sorted(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = p * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    if i + 1 < v.len() {
        v[i] * (1.0 - f) + v[i + 1] * f
    } else {
        v[i]
    }
}

/// Mean and sample standard deviation of the values an iterator yields (NaN when none), in
/// two passes and without collecting them (the trial loop must not allocate).
pub fn mean_sd<I: Iterator<Item = f64>>(values: impl Fn() -> I) -> (f64, f64) {
    let (n, sum) = values().fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = sum / n as f64;
    let var = if n > 1 {
        values().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// A histogram for step times in ns: 1 ns to 10 s, 3 significant digits.
pub fn new_histogram() -> hdrhistogram::Histogram<u64> {
    hdrhistogram::Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("valid bounds")
}

/// Largest number of non-zero differences for which [`wilcoxon_p`] uses the exact null
/// distribution (scipy's limit for `method="auto"`).
pub const EXACT_MAX_N: usize = 50;

/// The exact null distribution of the signed-rank statistic `W+` for `n` differences:
/// `P(W+ = k)` for `k = 0..=n(n+1)/2` (each subset of the ranks `1..=n` equally likely). The
/// subset counts are exact in `f64` for `n <= 50` (at most `2^50`).
pub fn signed_rank_pmf(n: usize) -> Vec<f64> {
    let max = n * (n + 1) / 2;
    let mut count = vec![0.0f64; max + 1];
    count[0] = 1.0;
    for r in 1..=n {
        for k in (r..=r * (r + 1) / 2).rev() {
            count[k] += count[k - r];
        }
    }
    let total = 2f64.powi(n as i32);
    count.iter().map(|c| c / total).collect()
}

/// Two-sided Wilcoxon signed-rank p of paired differences `d` (non-finite values left out).
/// Zero differences are dropped and tied `|d|` get their average rank (scipy's
/// `zero_method="wilcox"`). With at most [`EXACT_MAX_N`] non-zero differences the p is exact, as
/// scipy's `wilcoxon(d, method="exact")`: `2 min(P(W+ >= floor(w)), P(W+ <= ceil(w)))`, at most
/// 1 (with ties `w` may be fractional; rounding outward keeps the test conservative). Above,
/// the normal approximation with the tie-corrected variance and no continuity correction
/// (`method="asymptotic", correction=False`). 1 when no difference is non-zero.
pub fn wilcoxon_p(d: &[f64]) -> f64 {
    let mut v: Vec<f64> = d
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x != 0.0)
        .collect();
    let n = v.len();
    if n == 0 {
        return 1.0;
    }
    v.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    let (mut w_plus, mut ties) = (0.0, 0.0);
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && v[j + 1].abs() == v[i].abs() {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        w_plus += rank * v[i..=j].iter().filter(|x| **x > 0.0).count() as f64;
        i = j + 1;
    }
    if n <= EXACT_MAX_N {
        let pmf = signed_rank_pmf(n);
        let lo = w_plus.ceil() as usize;
        let hi = w_plus.floor() as usize;
        let cdf: f64 = pmf[..=lo.min(pmf.len() - 1)].iter().sum();
        let sf: f64 = pmf[hi.min(pmf.len() - 1)..].iter().sum();
        return (2.0 * cdf.min(sf)).min(1.0);
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let var = (nf * (nf + 1.0) * (2.0 * nf + 1.0) - ties / 2.0) / 24.0;
    if var <= 0.0 {
        return 1.0;
    }
    let z = (w_plus - mean).abs() / var.sqrt();
    libm::erfc(z / std::f64::consts::SQRT_2)
}

/// Percentile bootstrap 95 % interval of `stat` over `resamples` resamples of `groups` drawn
/// with replacement (whole groups: a cluster bootstrap when each group is one subject's
/// values), from a ChaCha8 stream seeded with `seed`. `None` without groups.
pub fn cluster_bootstrap_ci(
    groups: &[Vec<f64>],
    stat: impl Fn(&[f64]) -> f64,
    resamples: usize,
    seed: u64,
) -> Option<(f64, f64)> {
    use rand::{Rng, SeedableRng};
    if groups.is_empty() || resamples == 0 {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut sample = Vec::new();
    let mut boot: Vec<f64> = (0..resamples)
        .map(|_| {
            sample.clear();
            for _ in 0..groups.len() {
                sample.extend_from_slice(&groups[rng.random_range(0..groups.len())]);
            }
            stat(&sample)
        })
        .collect();
    boot.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| boot[((p * resamples as f64) as usize).min(resamples - 1)];
    Some((at(0.025), at(0.975)))
}

/// Percentile bootstrap 95 % interval of `stat` over `resamples` resamples in which each stratum
/// (a seed's subjects) is resampled within itself, with replacement and at its own size (a
/// stratified cluster bootstrap: subjects nested in seeds), from a ChaCha8 stream seeded with
/// `seed`. One stratum of one-value groups draws what [`cluster_bootstrap_ci`] draws. `None`
/// without units.
pub fn stratified_bootstrap_ci<T>(
    strata: &[Vec<&T>],
    mut stat: impl FnMut(&[&T]) -> f64,
    resamples: usize,
    seed: u64,
) -> Option<(f64, f64)> {
    use rand::{Rng, SeedableRng};
    if strata.iter().all(Vec::is_empty) || resamples == 0 {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut sample: Vec<&T> = Vec::new();
    let mut boot: Vec<f64> = (0..resamples)
        .map(|_| {
            sample.clear();
            for units in strata.iter().filter(|u| !u.is_empty()) {
                for _ in 0..units.len() {
                    sample.push(units[rng.random_range(0..units.len())]);
                }
            }
            stat(&sample)
        })
        .collect();
    boot.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| boot[((p * resamples as f64) as usize).min(resamples - 1)];
    Some((at(0.025), at(0.975)))
}

/// The smallest true effect a test at two-sided 5 % detects with 80 % power, from the width of
/// its 95 % interval: `(z_0.975 + z_0.8) se` with `se = width / (2 z_0.975)` (the normal
/// approximation; ours).
pub fn detectable_effect(ci: (f64, f64)) -> f64 {
    const Z_975: f64 = 1.959_963_984_540_054;
    const Z_80: f64 = 0.841_621_233_572_914_3;
    (Z_975 + Z_80) * (ci.1 - ci.0) / (2.0 * Z_975)
}

/// Sample standard deviation of the finite values (NaN with fewer than two).
pub fn sd(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let finite = values.filter(|x| x.is_finite());
    let n = finite.clone().count();
    if n < 2 {
        return f64::NAN;
    }
    mean_sd(|| finite.clone()).1
}

/// One-way random-effects intra-class correlation ICC(1) of values grouped by cluster (e.g. a
/// subject's trials): the share of the variance between clusters. Groups of unequal size use
/// the usual `n0` adjustment; NaN with fewer than two groups or no within-group spread to
/// compare against.
pub fn icc1(groups: &[Vec<f64>]) -> f64 {
    let k = groups.len();
    let n: usize = groups.iter().map(Vec::len).sum();
    if k < 2 || n <= k {
        return f64::NAN;
    }
    let grand = groups.iter().flatten().sum::<f64>() / n as f64;
    let (mut ssb, mut ssw) = (0.0, 0.0);
    for g in groups {
        let m = g.iter().sum::<f64>() / g.len() as f64;
        ssb += g.len() as f64 * (m - grand).powi(2);
        ssw += g.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    }
    let msb = ssb / (k - 1) as f64;
    let msw = ssw / (n - k) as f64;
    let n0 = (n as f64
        - groups
            .iter()
            .map(|g| (g.len() * g.len()) as f64)
            .sum::<f64>()
            / n as f64)
        / (k - 1) as f64;
    (msb - msw) / (msb + (n0 - 1.0) * msw)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_stratified_bootstrap_of_one_stratum_is_the_cluster_bootstrap() {
        let groups: Vec<Vec<f64>> = (0..10).map(|k| vec![(k * k) as f64 * 0.3 - 4.0]).collect();
        let median = |v: &[f64]| median_iqr(v).0;
        let one = cluster_bootstrap_ci(&groups, median, 2000, 9).unwrap();
        let units: Vec<&f64> = groups.iter().map(|g| &g[0]).collect();
        let stat = |v: &[&f64]| median(&v.iter().map(|x| **x).collect::<Vec<_>>());
        let strat = stratified_bootstrap_ci(std::slice::from_ref(&units), stat, 2000, 9).unwrap();
        assert_eq!(one, strat);
        // Two strata of very different levels: every resample keeps five of each, so the
        // interval of the mean stays at their midpoint; pooled as one, it would wander.
        let low: Vec<f64> = (0..5).map(|k| k as f64 * 0.01).collect();
        let high: Vec<f64> = (0..5).map(|k| 10.0 + k as f64 * 0.01).collect();
        let mean = |v: &[&f64]| v.iter().map(|x| **x).sum::<f64>() / v.len() as f64;
        let strata = [low.iter().collect::<Vec<_>>(), high.iter().collect()];
        let (lo, hi) = stratified_bootstrap_ci(&strata, mean, 2000, 9).unwrap();
        assert!(lo > 4.99 && hi < 5.05, "[{lo}, {hi}]");
        let pooled: Vec<&f64> = low.iter().chain(&high).collect();
        let (plo, phi) = stratified_bootstrap_ci(&[pooled], mean, 2000, 9).unwrap();
        assert!(plo < 3.5 && phi > 6.5, "[{plo}, {phi}]");
        assert!(stratified_bootstrap_ci::<f64>(&[vec![], vec![]], mean, 10, 1).is_none());
    }

    #[test]
    fn the_detectable_effect_is_2_8_standard_errors() {
        // A 95 % interval of half-width 1.96 is one standard error each way.
        let d = detectable_effect((-1.959_963_984_540_054, 1.959_963_984_540_054));
        assert!((d - 2.801_585_218).abs() < 1e-8, "{d}");
        assert!(sd([1.0, f64::NAN].into_iter()).is_nan());
        assert!((sd([1.0, 3.0, f64::INFINITY].into_iter()) - 2f64.sqrt()).abs() < 1e-12);
    }

    use super::*;

    #[test]
    fn the_exact_distribution_sums_to_one_and_is_symmetric() {
        for n in [1, 2, 5, 20, 50] {
            let p = signed_rank_pmf(n);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            for k in 0..p.len() {
                assert_eq!(p[k], p[p.len() - 1 - k]);
            }
        }
        // n = 3: W+ in 0..=6 with counts 1, 1, 1, 2, 1, 1, 1.
        assert_eq!(
            signed_rank_pmf(3),
            [1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0].map(|c| c / 8.0)
        );
    }

    #[test]
    fn the_smallest_exact_p_is_the_distributions() {
        // Two positive differences: the exact two-sided p is 2 P(W+ = 3) = 0.5 (the normal
        // approximation gave 0.18).
        assert_eq!(wilcoxon_p(&[1.0, 2.0]), 0.5);
        assert_eq!(wilcoxon_p(&[0.0, 0.0]), 1.0);
        assert_eq!(wilcoxon_p(&[]), 1.0);
        // Ten of ten positive: 2 / 2^10.
        let d: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(wilcoxon_p(&d), 2.0 / 1024.0);
    }

    #[test]
    fn icc_is_one_between_constant_clusters_and_near_zero_for_noise() {
        assert!((icc1(&[vec![1.0, 1.0], vec![5.0, 5.0], vec![9.0, 9.0]]) - 1.0).abs() < 1e-12);
        let noise: Vec<Vec<f64>> = (0..40)
            .map(|s| (0..5).map(|t| ((s * 7 + t * 13) % 11) as f64).collect())
            .collect();
        assert!(icc1(&noise).abs() < 0.2, "{}", icc1(&noise));
        assert!(icc1(&[vec![1.0, 2.0]]).is_nan());
    }

    #[test]
    fn the_cluster_bootstrap_resamples_whole_clusters() {
        // Every cluster holds one value twice: any resample's median is one of the values.
        let groups = vec![vec![1.0, 1.0], vec![2.0, 2.0], vec![3.0, 3.0]];
        let (lo, hi) = cluster_bootstrap_ci(&groups, |v| median_iqr(v).0, 500, 7).unwrap();
        assert!(lo >= 1.0 && hi <= 3.0 && lo <= hi);
        assert_eq!(
            cluster_bootstrap_ci(&groups, |v| median_iqr(v).0, 500, 7),
            Some((lo, hi))
        );
        assert!(cluster_bootstrap_ci(&[], |v| v[0], 10, 1).is_none());
    }
}
