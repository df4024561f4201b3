//! Shared inputs for the benchmarks: deterministic, representative joint configurations.

use ivf_kinematics::Q7;

/// A set of configurations spread over the KUKA workspace, away from singularities, so that a
/// benchmark does not measure one lucky point.
pub fn sample_configurations(n: usize) -> Vec<Q7> {
    // A fixed low-discrepancy sequence (golden-ratio steps) within +-1 rad per joint.
    let g = 0.618_033_988_749_895_f64;
    (0..n)
        .map(|k| {
            Q7::from_fn(|i, _| {
                let u = ((k as f64 + 1.0) * g * (i as f64 + 1.0)).fract();
                (2.0 * u - 1.0) * if i == 3 { 0.8 } else { 1.0 } + if i == 3 { -1.0 } else { 0.0 }
            })
        })
        .collect()
}
