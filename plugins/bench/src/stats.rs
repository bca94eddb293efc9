//! The statistics every benchmark reports: medians, the 95th percentile,
//! the best and the median of timed passes.
//!
//! Sorting is by [`f64::total_cmp`], so every helper gives the same answer
//! for the same values in any order.
//!
//! ```
//! use waymaker_bench::stats::{max, median, min, p95, upper_median};
//! let mut v = [4.0, 1.0, 3.0, 2.0];
//! assert_eq!(median(&mut v), Some(2.5));
//! assert_eq!(upper_median(&mut v), Some(3.0));
//! assert_eq!(p95(&mut v), Some(4.0));
//! assert_eq!((min(&v), max(v)), (Some(1.0), 4.0));
//! assert_eq!(median(&mut []), None);
//! ```

/// Median of `v` (sorted in place): the mean of the two middle values for
/// an even count; `None` when empty.
pub fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The value at index `len / 2` of `v` (sorted in place): the median for an
/// odd count, the upper of the two middle values for an even one, always
/// one of the measured values (the median pass, the median repeat);
/// `None` when empty.
pub fn upper_median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// 95th percentile of `v` by nearest rank (sorted in place); `None` when
/// empty.
pub fn p95(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((0.95 * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

/// The smallest value of `v` (the first in the order of [`f64::total_cmp`]);
/// `None` when empty.
pub fn min(v: &[f64]) -> Option<f64> {
    v.iter().copied().min_by(f64::total_cmp)
}

/// The largest of `values`, 0 when there are none (NaN is skipped): the
/// best rate or the largest ratio, all non-negative.
pub fn max(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, f64::max)
}

/// Runs `time` `passes` times (at least once); `time` returns a time and an
/// answer that is the same in every pass (a count of valid states, say).
/// Returns the [`upper_median`] time, the smallest time and the last
/// pass's answer.
pub fn median_pass<T>(passes: usize, mut time: impl FnMut() -> (f64, T)) -> (f64, f64, T) {
    let mut times = Vec::with_capacity(passes.max(1));
    let (t, mut answer) = time();
    times.push(t);
    for _ in 1..passes.max(1) {
        let (t, a) = time();
        times.push(t);
        answer = a;
    }
    let fastest = min(&times).expect("at least one pass");
    let median = upper_median(&mut times).expect("at least one pass");
    (median, fastest, answer)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_pass_reports_the_upper_median_the_fastest_and_the_last_answer() {
        let mut times = [5.0, 1.0, 3.0, 2.0].into_iter();
        let mut pass = 0;
        let (median, fastest, last) = median_pass(4, || {
            pass += 1;
            (times.next().unwrap(), pass)
        });
        assert_eq!((median, fastest, last), (3.0, 1.0, 4));
        // Zero passes still run one.
        assert_eq!(median_pass(0, || (7.0, ())), (7.0, 7.0, ()));
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let mut v: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        assert_eq!(p95(&mut v), Some(19.0));
        assert_eq!(p95(&mut [2.0]), Some(2.0));
        assert_eq!(p95(&mut []), None);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(upper_median(&mut []), None);
        assert_eq!(max([]), 0.0);
        assert_eq!(min(&[]), None);
    }
}
