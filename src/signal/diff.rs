//! Numerical differentiation by central differences (MATLAB `gradient` on a uniform grid).

/// `yd = [y2 - y1, (y3 - y1)/2, ..., (yn - y(n-2))/2, yn - y(n-1)] / dt`: central
/// differences inside, one-sided at both ends.
pub fn central_difference(y: &[f64], dt: f64) -> Vec<f64> {
    (0..y.len()).map(|k| central_difference_at(|i| y[i], y.len(), k, dt)).collect()
}

/// Sample `k` of [`central_difference`] of a series of `n` samples read through `y` (the
/// same operations, so the same bits): a derivative over part of a long series without the
/// whole of it.
#[inline]
pub fn central_difference_at(y: impl Fn(usize) -> f64, n: usize, k: usize, dt: f64) -> f64 {
    if n < 2 {
        0.0
    } else if k == 0 {
        (y(1) - y(0)) / dt
    } else if k == n - 1 {
        (y(n - 1) - y(n - 2)) / dt
    } else {
        (y(k + 1) - y(k - 1)) / (2.0 * dt)
    }
}
