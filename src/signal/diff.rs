//! Numerical differentiation by central differences (MATLAB `gradient` on a uniform grid).

/// `yd = [y2 - y1, (y3 - y1)/2, ..., (yn - y(n-2))/2, yn - y(n-1)] / dt`: central
/// differences inside, one-sided at both ends.
pub fn central_difference(y: &[f64], dt: f64) -> Vec<f64> {
    let n = y.len();
    match n {
        0 => Vec::new(),
        1 => vec![0.0],
        _ => (0..n)
            .map(|k| {
                if k == 0 {
                    (y[1] - y[0]) / dt
                } else if k == n - 1 {
                    (y[n - 1] - y[n - 2]) / dt
                } else {
                    (y[k + 1] - y[k - 1]) / (2.0 * dt)
                }
            })
            .collect(),
    }
}
