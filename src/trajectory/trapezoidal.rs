//! EMPS-style excitation (paper section VI-D): a periodic concatenation of
//! trapezoidal-velocity moves (bang-bang acceleration) of different amplitudes and speeds,
//! with rests between them, for one joint.

use super::Trajectory;
use crate::error::{Error, Result};

/// One point-to-point move: to `target` with at most `v_max` and `a_max`, then `dwell` s at
/// rest.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Move {
    pub target: f64,
    pub v_max: f64,
    pub a_max: f64,
    #[serde(default)]
    pub dwell: f64,
}

/// Piecewise-constant acceleration segment.
#[derive(Debug, Clone, Copy)]
struct Segment {
    t0: f64,
    q0: f64,
    v0: f64,
    a: f64,
}

/// A periodic sequence of trapezoidal moves from `start`, ending back at `start`.
#[derive(Debug, Clone)]
pub struct Trapezoidal {
    segments: Vec<Segment>,
    cycle: f64,
}

impl Trapezoidal {
    /// Moves from `start` (the last move should return to it for a periodic cycle); the
    /// cycle is padded with rest to `cycle` seconds if given (error if the moves are longer).
    pub fn new(start: f64, moves: &[Move], cycle: Option<f64>) -> Result<Trapezoidal> {
        let mut segments = Vec::new();
        let (mut t, mut q) = (0.0, start);
        for (i, m) in moves.iter().enumerate() {
            let ok = |v: f64| v.is_finite() && v > 0.0;
            if !ok(m.v_max) || !ok(m.a_max) || !m.target.is_finite() || !(m.dwell >= 0.0) {
                return Err(Error::setting(format!("trajectory.moves[{i}]"), "v_max and a_max must be positive, dwell non-negative"));
            }
            let dist = m.target - q;
            let s = dist.signum();
            let d = dist.abs();
            if d > 0.0 {
                // Triangular profile when the distance is too short to reach v_max.
                let v = m.v_max.min((d * m.a_max).sqrt());
                let ta = v / m.a_max;
                let tc = (d - v * ta) / v;
                segments.push(Segment { t0: t, q0: q, v0: 0.0, a: s * m.a_max });
                let q1 = q + s * 0.5 * v * ta;
                segments.push(Segment { t0: t + ta, q0: q1, v0: s * v, a: 0.0 });
                let q2 = q1 + s * v * tc;
                segments.push(Segment { t0: t + ta + tc, q0: q2, v0: s * v, a: -s * m.a_max });
                t += 2.0 * ta + tc;
                q = m.target;
            }
            segments.push(Segment { t0: t, q0: q, v0: 0.0, a: 0.0 });
            t += m.dwell;
        }
        if segments.is_empty() {
            segments.push(Segment { t0: 0.0, q0: start, v0: 0.0, a: 0.0 });
        }
        let cycle = match cycle {
            Some(c) if c + 1e-12 < t => {
                return Err(Error::setting("trajectory.cycle", format!("{c} s is shorter than the moves ({t} s)")))
            }
            Some(c) => c,
            None => t,
        };
        if !(cycle > 0.0) {
            return Err(Error::setting("trajectory", "the cycle has zero length"));
        }
        if (q - start).abs() > 1e-12 {
            return Err(Error::setting("trajectory.moves", "the last move must return to the start position for a periodic cycle"));
        }
        Ok(Trapezoidal { segments, cycle })
    }

    /// The EMPS excitation used in the paper's simulation study: six moves between 0 and
    /// 0.2 m, plateau speeds 0.08-0.2 m/s, accelerations up to 2.5 m/s^2, a direct reversal
    /// through zero velocity, rests, cycle 6.2 s. Every segment lasts a whole number of
    /// milliseconds, so that at 1 kHz the acceleration switches on controller samples, as a
    /// sampled trajectory generator's does (a switch inside a zero-order hold is a torque the
    /// controller cannot apply, and biases the identification).
    pub fn emps_cycle() -> Trapezoidal {
        let mv = |target, v_max, a_max, dwell| Move { target, v_max, a_max, dwell };
        let moves = [
            mv(0.10, 0.20, 2.5, 0.15),
            mv(0.16, 0.08, 1.0, 0.15),
            mv(0.04, 0.15, 2.0, 0.0),
            mv(0.20, 0.16, 2.0, 0.2),
            mv(0.12, 0.08, 2.5, 0.15),
            mv(0.00, 0.20, 2.5, 0.0),
        ];
        Trapezoidal::new(0.0, &moves, Some(6.2)).expect("valid moves")
    }

    pub fn cycle(&self) -> f64 {
        self.cycle
    }
}

impl Trajectory for Trapezoidal {
    fn dof(&self) -> usize {
        1
    }
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        // Times within 1e-9 s of a boundary belong to the segment that starts there, so that a
        // boundary on a controller sample (t = k T) is not decided by round-off.
        let eps = 1e-9;
        let mut tc = t.rem_euclid(self.cycle);
        if self.cycle - tc < eps {
            tc = 0.0;
        }
        let i = self.segments.partition_point(|s| s.t0 <= tc + eps).saturating_sub(1);
        let s = &self.segments[i];
        let tau = tc - s.t0;
        q[0] = s.q0 + s.v0 * tau + 0.5 * s.a * tau * tau;
        qd[0] = s.v0 + s.a * tau;
        qdd[0] = s.a;
    }
    fn period(&self) -> Option<f64> {
        Some(self.cycle)
    }
    fn next_switch(&self, t0: f64, t1: f64) -> Option<f64> {
        let eps = 1e-9;
        if !(t1 - t0 > 2.0 * eps) {
            return None;
        }
        // Segment starts (and the cycle's end) in this cycle and the next one.
        let base = (t0 / self.cycle).floor() * self.cycle;
        for c in 0..2 {
            let off = base + c as f64 * self.cycle;
            for s in self.segments.iter().map(|s| s.t0).chain(std::iter::once(self.cycle)) {
                let ts = off + s;
                if ts > t0 + eps && ts < t1 - eps {
                    return Some(ts);
                }
                if ts >= t1 - eps {
                    return None;
                }
            }
        }
        None
    }
}
