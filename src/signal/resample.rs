//! Logs with irregular time stamps onto a uniform grid, and sub-sample shifts of a channel.
//!
//! Positions are interpolated by a natural cubic spline: they are differentiated twice
//! afterwards, and a spline's second derivative is continuous, where piecewise-linear
//! interpolation would put a kink (an acceleration impulse) at every original sample.
//! Torques (and logged velocities, accelerations) are interpolated linearly: they carry
//! sensor noise, which a cubic would overshoot on, while a linear interpolant is a convex
//! combination of neighbouring samples (no new extremes, no bias on a piecewise-constant
//! drive command).

use crate::error::{Error, Result};

/// What the time stamps of a log look like.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Jitter {
    /// Mean step and its standard deviation [s].
    pub mean_step: f64,
    pub std_step: f64,
    /// The median step [s]: the logger's nominal period, which dropped packets (long steps)
    /// do not lengthen as they do the mean.
    pub median_step: f64,
    /// The largest step and the (1-based) row it ends at.
    pub max_step: f64,
    pub max_row: usize,
    pub min_step: f64,
    /// Steps longer than 1.5 median steps (dropped packets), and the samples missing in them
    /// (each gap's length in median steps, less one, rounded).
    pub gaps: usize,
    pub missing_samples: usize,
}

impl Jitter {
    /// The rate of the median step [Hz].
    pub fn median_rate(&self) -> f64 {
        1.0 / self.median_step
    }
}

/// The steps of strictly increasing time stamps (an error names a row where time does not
/// increase).
pub fn jitter(t: &[f64], source: &str) -> Result<Jitter> {
    if t.len() < 3 {
        return Err(Error::data(source, format!("only {} samples", t.len())));
    }
    let m = (t.len() - 1) as f64;
    let mean = (t[t.len() - 1] - t[0]) / m;
    let mut steps = Vec::with_capacity(t.len() - 1);
    let (mut var, mut max_step, mut max_row, mut min_step) = (0.0, 0.0, 0, f64::INFINITY);
    for k in 1..t.len() {
        let s = t[k] - t[k - 1];
        if !(s > 0.0) {
            return Err(Error::data(source, format!("time is not increasing at row {} (t = {} after {})", k + 1, t[k], t[k - 1])));
        }
        var += (s - mean) * (s - mean);
        if s > max_step {
            max_step = s;
            max_row = k + 1;
        }
        min_step = min_step.min(s);
        steps.push(s);
    }
    let half = steps.len() / 2;
    let median = *steps.select_nth_unstable_by(half, f64::total_cmp).1;
    let (mut gaps, mut missing) = (0, 0);
    for s in steps.iter().filter(|s| **s > 1.5 * median) {
        gaps += 1;
        missing += ((s / median).round() as usize).saturating_sub(1);
    }
    Ok(Jitter { mean_step: mean, std_step: (var / m).sqrt(), median_step: median, max_step, max_row, min_step, gaps, missing_samples: missing })
}

/// Second derivatives of the natural cubic spline through `(t, x)` (tridiagonal solve).
fn spline_moments(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm on h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}).
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        let rhs = 6.0 * ((x[i + 1] - x[i]) / h1 - (x[i] - x[i - 1]) / h0);
        let diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
        c[i] = h1 / diag;
        d[i] = (rhs - h0 * d[i - 1]) / diag;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

/// `x` sampled at the increasing `grid` by a natural cubic spline through `(t, x)`; grid
/// points outside `[t_0, t_last]` take the end values.
pub fn spline_at(t: &[f64], x: &[f64], grid: &[f64]) -> Vec<f64> {
    let m = spline_moments(t, x);
    sample_at(t, x, grid, |i, g| {
        let h = t[i + 1] - t[i];
        let (a, b) = ((t[i + 1] - g) / h, (g - t[i]) / h);
        a * x[i] + b * x[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0
    })
}

/// `x` sampled at the increasing `grid` by linear interpolation (end values outside).
pub fn linear_at(t: &[f64], x: &[f64], grid: &[f64]) -> Vec<f64> {
    sample_at(t, x, grid, |i, g| {
        let w = (g - t[i]) / (t[i + 1] - t[i]);
        x[i] + w * (x[i + 1] - x[i])
    })
}

/// `x` at each point of the increasing `grid`: the end values outside `[t_0, t_last]`, else
/// `inside(i, g)` on the interval `t[i] < g <= t[i + 1]`, found by one forward scan.
fn sample_at(t: &[f64], x: &[f64], grid: &[f64], inside: impl Fn(usize, f64) -> f64) -> Vec<f64> {
    let mut i = 0;
    grid.iter()
        .map(|&g| {
            if g <= t[0] {
                return x[0];
            }
            if g >= t[t.len() - 1] {
                return x[x.len() - 1];
            }
            while t[i + 1] < g {
                i += 1;
            }
            inside(i, g)
        })
        .collect()
}

/// A uniform series (`x[k]` at `k dt`) at time `s` by cubic Hermite interpolation with
/// central-difference slopes (Catmull-Rom), clamped at the ends.
#[inline]
pub fn uniform_cubic_at(x: &[f64], dt: f64, s: f64) -> f64 {
    let n = x.len();
    let u = s / dt;
    if u <= 0.0 {
        return x[0];
    }
    if u >= (n - 1) as f64 {
        return x[n - 1];
    }
    let k = u.floor() as usize;
    let f = u - k as f64;
    let at = |i: isize| x[i.clamp(0, n as isize - 1) as usize];
    let (p0, p1, p2, p3) = (at(k as isize - 1), at(k as isize), at(k as isize + 1), at(k as isize + 2));
    let (m1, m2) = (0.5 * (p2 - p0), 0.5 * (p3 - p1));
    let (f2, f3) = (f * f, f * f * f);
    (2.0 * f3 - 3.0 * f2 + 1.0) * p1 + (f3 - 2.0 * f2 + f) * m1 + (-2.0 * f3 + 3.0 * f2) * p2 + (f3 - f2) * m2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splines_reproduce_smooth_signals_and_linear_interpolation_is_exact_on_lines() {
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 1e-3 + 3e-4 * ((k * 7919) % 13) as f64 / 13.0).collect();
        let x: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
        let grid: Vec<f64> = (10..390).map(|k| k as f64 * 1e-3).collect();
        let s = spline_at(&t, &x, &grid);
        let worst = grid.iter().zip(&s).map(|(g, v)| (v - (6.0 * g).sin()).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst}");
        let line: Vec<f64> = t.iter().map(|t| 2.0 * t - 1.0).collect();
        let l = linear_at(&t, &line, &grid);
        assert!(grid.iter().zip(&l).all(|(g, v)| (v - (2.0 * g - 1.0)).abs() < 1e-12));
        let u: Vec<f64> = (0..100).map(|k| (0.1 * k as f64).sin()).collect();
        assert!((uniform_cubic_at(&u, 0.1, 2.55) - 2.55f64.sin()).abs() < 1e-4);
        let j = jitter(&t, "t").unwrap();
        assert!(j.max_step > j.mean_step && j.min_step < j.mean_step && j.max_row >= 2);
        assert_eq!((j.gaps, j.missing_samples), (0, 0));
        // Dropped packets: a log at 1 kHz missing samples 100, 200-202 and 300-307.
        let dropped: Vec<f64> = (0..1000).filter(|k| !(*k == 100 || (200..=202).contains(k) || (300..=307).contains(k))).map(|k| k as f64 * 1e-3).collect();
        let d = jitter(&dropped, "t").unwrap();
        assert!((d.median_step - 1e-3).abs() < 1e-12 && d.mean_step > 1.01e-3, "{d:?}");
        assert_eq!((d.gaps, d.missing_samples, d.max_row), (3, 12, 297));
        assert!(jitter(&[0.0, 1.0, 1.0], "t").unwrap_err().to_string().contains("row 3"));
    }
}
