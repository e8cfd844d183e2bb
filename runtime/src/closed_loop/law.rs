//! What a controller decides: a feedback law on one interval.

use crate::sqp::SqpStatus;

/// The law on `[start, end]`: `µ(t, x) = v_ref + K (x − q(t))`, where the
/// reference `q̇ = f(q, 0) + G v_ref`, `q(start) = centre`.
///
/// The interval is cut into `samples` equal parts; where the law comes
/// with a tube, `inverse_shapes` holds `Q⁻¹` at their `samples + 1` ends
/// (the start included) and a trajectory leaves the tube where
/// `(x − q)ᵀ Q⁻¹ (x − q) > 1` there.
#[derive(Clone, Debug, PartialEq)]
pub struct Law {
    /// Start of the interval (s, since the maneuver started).
    pub start: f64,
    /// End of the interval (s).
    pub end: f64,
    /// Reference control (NQ).
    pub v_ref: Vec<f64>,
    /// K (NQ × NS, row-major); empty for the open loop `µ = v_ref`.
    pub gain: Vec<f64>,
    /// q(start) (NS); unused in the open loop.
    pub centre: Vec<f64>,
    /// Equal parts of the interval (≥ 1).
    pub samples: usize,
    /// `Q⁻¹` (NS × NS, row-major) at the parts' ends, or empty: no tube.
    pub inverse_shapes: Vec<Vec<f64>>,
}

impl Law {
    /// `µ(x)` for the state x and reference q (NS each), into `v` (NQ).
    pub fn control(&self, x: &[f64], q: &[f64], v: &mut [f64]) {
        let n = x.len();
        for (i, vi) in v.iter_mut().enumerate() {
            *vi = self.v_ref[i];
            if let Some(row) = self.gain.get(i * n..(i + 1) * n) {
                *vi += (0..n).map(|c| row[c] * (x[c] - q[c])).sum::<f64>();
            }
        }
    }

    /// Whether the law feeds the state back (and so needs q).
    pub fn is_feedback(&self) -> bool {
        !self.gain.is_empty()
    }
}

/// A controller's answer at one interval's start.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// The law until `law.end`.
    pub law: Law,
    /// Whether a re-solve replaced the plan for it.
    pub replanned: bool,
    /// The re-solve's status (`None`: none ran). A re-solve that makes no
    /// plan keeps the last one (`replanned` false), and `message` says why.
    pub status: Option<SqpStatus>,
    /// Empty, or why the re-solve was not used.
    pub message: String,
    /// Wall time of the re-solve (s; 0 without one).
    pub solve_seconds: f64,
    /// The plan's arrival time (s, since the maneuver started).
    pub arrival: f64,
}

/// Decides, from the state measured at the start of each interval, which
/// law to apply until the interval ends.
pub trait Controller {
    /// The decision at time t for the measured state s (NS).
    fn decide(&mut self, t: f64, s: &[f64]) -> Decision;
}
