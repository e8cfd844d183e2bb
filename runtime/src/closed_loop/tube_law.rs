//! The offline tube's feedback law, applied without re-solving.

use super::{Controller, Decision, Law};
use crate::tube::propagate::{IntervalFeedback, Tube};
use nalgebra::DMatrix;

/// `µ(t, x) = v_ref,k + K_k (x − q(t))` on interval k of a solved tube, whose
/// centre q restarts from the tube's centre at every interval start.
#[derive(Clone, Debug)]
pub struct TubeLaw {
    laws: Vec<Law>,
}

impl TubeLaw {
    /// The law of `tube`, sampled `steps_per_interval` times per interval of
    /// `law`; `None` if a sample's Q is not positive definite or the
    /// sizes do not match.
    pub fn new(
        tube: &Tube,
        law: &[IntervalFeedback],
        steps_per_interval: usize,
    ) -> Option<TubeLaw> {
        if law.is_empty() || tube.t.len() != law.len() * steps_per_interval + 1 {
            return None;
        }
        let n = tube.q[0].len();
        let inverse = |q: &[f64]| {
            let c = DMatrix::from_row_slice(n, n, q).cholesky()?;
            // Row-major and column-major agree: Q⁻¹ is symmetric.
            Some(c.inverse().as_slice().to_vec())
        };
        let inverses = tube
            .shape
            .iter()
            .map(|q| inverse(q))
            .collect::<Option<Vec<_>>>()?;
        let laws = (law.iter().enumerate())
            .map(|(k, interval)| {
                let (a, b) = (k * steps_per_interval, (k + 1) * steps_per_interval);
                let mut inverse_shapes = inverses[a..=b].to_vec();
                // Where the next interval's centre was moved onto the plan,
                // this interval ends in the tube before the move.
                if let Some(m) = tube.moves.iter().find(|m| m.interval == k + 1) {
                    *inverse_shapes.last_mut().expect("samples") = inverse(&m.shape)?;
                }
                Some(Law {
                    start: tube.t[a],
                    end: tube.t[b],
                    v_ref: interval.v_ref.clone(),
                    gain: interval.gain.clone(),
                    centre: tube.q[a].clone(),
                    samples: steps_per_interval,
                    inverse_shapes,
                })
            })
            .collect::<Option<_>>()?;
        Some(TubeLaw { laws })
    }

    /// The law of interval k.
    pub(super) fn interval(&self, k: usize) -> &Law {
        &self.laws[k]
    }

    /// The tube's end time (s).
    pub fn arrival(&self) -> f64 {
        self.laws.last().map_or(0.0, |l| l.end)
    }
}

impl Controller for TubeLaw {
    /// The law of the interval that contains t (the last one after the end).
    fn decide(&mut self, t: f64, _s: &[f64]) -> Decision {
        let arrival = self.arrival();
        let tolerance = 1e-9 * arrival.max(1.0);
        let k = self
            .laws
            .iter()
            .rposition(|l| l.start <= t + tolerance)
            .unwrap_or(0);
        let mut law = self.laws[k].clone();
        if t >= arrival - tolerance {
            // Past the arrival: nothing left to follow.
            law.start = t;
            law.end = t;
        }
        Decision {
            law,
            replanned: false,
            status: None,
            message: String::new(),
            solve_seconds: 0.0,
            arrival,
        }
    }
}
