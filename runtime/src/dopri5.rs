//! Adaptive Dormand–Prince 5(4) for simulating a model in real time.
//!
//! Integrates `ṡ = f(s, w(t)) + G v(t)` with the classic Dormand–Prince
//! tableau (FSAL), the fifth-order solution propagated and the embedded
//! fourth-order one estimating the error; the step is accepted when
//! `‖e / (atol + rtol · max(|s|, |s_new|))‖_RMS ≤ 1` and resized by
//! `0.9 · err^(−1/5)` (clamped to [0.2, 5]). Inputs v and w are evaluated at
//! the stage times, so piecewise-constant inputs should be integrated piece
//! by piece (call once per piece).

use crate::Model;

/// Tolerances and limits of [`Dopri5::integrate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest number of steps (accepted or rejected) per call.
    pub max_steps: usize,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Dopri5 {
            rtol: 1e-9,
            atol: 1e-12,
            max_steps: 100_000,
        }
    }
}

/// Why an integration stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// The step size fell below what the time resolution allows.
    #[error("step size underflow at t = {t}")]
    StepTooSmall {
        /// Where it happened.
        t: f64,
    },
    /// More than `max_steps` steps.
    #[error("more than {steps} steps before t = {t}")]
    TooManySteps {
        /// The limit.
        steps: usize,
        /// How far it got.
        t: f64,
    },
    /// The model returned NaN or ∞.
    #[error("non-finite state at t = {t}")]
    NonFinite {
        /// Where it happened.
        t: f64,
    },
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (= the last row of A: FSAL) minus the fourth-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Dopri5 {
    /// Integrates from `(t0, s0)` to `t1` under inputs `v(t)` (NQ) and
    /// `w(t)` (NW); calls `accepted(t, s)` after every accepted step and
    /// returns the final state.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate<M: Model>(
        &self,
        m: &M,
        t0: f64,
        s0: &[f64],
        t1: f64,
        v: impl Fn(f64) -> Vec<f64>,
        w: impl Fn(f64) -> Vec<f64>,
        mut accepted: impl FnMut(f64, &[f64]),
    ) -> Result<Vec<f64>, IntegrationError> {
        let ns = M::NS;
        let rate = |t: f64, s: &[f64], out: &mut [f64]| {
            m.dynamics(s, &w(t), out);
            let u0 = ns - M::NQ;
            for (o, vi) in out[u0..].iter_mut().zip(v(t)) {
                *o += vi;
            }
        };
        let mut s = s0.to_vec();
        let mut t = t0;
        let mut k: Vec<Vec<f64>> = vec![vec![0.0; ns]; 7];
        let mut stage = vec![0.0; ns];
        let mut next = vec![0.0; ns];
        rate(t, &s, &mut k[0]);
        let span = t1 - t0;
        let mut h = (span / 100.0).min(span);
        for _ in 0..self.max_steps {
            if t >= t1 {
                return Ok(s);
            }
            h = h.min(t1 - t);
            if h <= 1e-14 * t.abs().max(1.0) {
                return Err(IntegrationError::StepTooSmall { t });
            }
            for st in 1..7 {
                for i in 0..ns {
                    stage[i] = s[i] + h * (0..st).map(|j| A[st][j] * k[j][i]).sum::<f64>();
                }
                rate(t + C[st] * h, &stage, &mut k[st]);
            }
            // k[6] was evaluated at the fifth-order solution (FSAL).
            next.copy_from_slice(&stage);
            let mut err2 = 0.0;
            for i in 0..ns {
                let e = h * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>();
                let scale = self.atol + self.rtol * s[i].abs().max(next[i].abs());
                err2 += (e / scale).powi(2);
            }
            let err = (err2 / ns as f64).sqrt();
            if !err.is_finite() || next.iter().any(|x| !x.is_finite()) {
                if h < 1e-12 {
                    return Err(IntegrationError::NonFinite { t });
                }
                h *= 0.2;
                continue;
            }
            if err <= 1.0 {
                t += h;
                s.copy_from_slice(&next);
                let last = k[6].clone();
                k[0].copy_from_slice(&last);
                accepted(t, &s);
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            h *= factor;
        }
        Err(IntegrationError::TooManySteps {
            steps: self.max_steps,
            t,
        })
    }
}
