//! Statistics at the bottom of the simulator, used by the trial loop and the reports alike:
//! median and IQR, mean and sd, and the step-time histogram.

use hdrhistogram::Histogram;

/// Median and interquartile range `(median, q1, q3)` of the finite values (linear
/// interpolation between order statistics; NaN when there are none).
pub fn median_iqr(values: &[f64]) -> (f64, f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x.fract());
        if i + 1 < v.len() {
            v[i] * (1.0 - f) + v[i + 1] * f
        } else {
            v[i]
        }
    };
    (q(0.5), q(0.25), q(0.75))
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
pub fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("valid bounds")
}
