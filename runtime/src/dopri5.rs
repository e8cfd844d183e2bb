//! Adaptive Dormand–Prince 5(4) for simulating a model in real time.
//!
//! Integrates `ṡ = f(s, w(t)) + G v(t)` with the classic Dormand–Prince
//! tableau (FSAL), the fifth-order solution propagated and the embedded
//! fourth-order one estimating the error; the step is accepted when
//! `‖e / (atol + rtol · max(|s|, |s_new|))‖_RMS ≤ 1` and resized by
//! `0.9 · err^(−1/5)` (clamped to [0.2, 5]). Inputs v and w are evaluated at
//! the stage times, so piecewise-constant inputs should be integrated interval
//! by interval (call once per interval).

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
        accepted: impl FnMut(f64, &[f64]),
    ) -> Result<Vec<f64>, IntegrationError> {
        let u0 = m.ns() - m.nq();
        let rate = |t: f64, s: &[f64], out: &mut [f64]| {
            m.dynamics(s, &w(t), out);
            for (o, vi) in out[u0..].iter_mut().zip(v(t)) {
                *o += vi;
            }
        };
        let mut s = s0.to_vec();
        self.solve(t0, &mut s, t1, &mut 0.0, rate, accepted)?;
        Ok(s)
    }

    /// Integrates `ẏ = rate(t, y)` (any dimension) from `(t0, y)` to `t1` in
    /// place, calling `accepted(t, y)` after every accepted step. `step` is
    /// the first trial step (0: a hundredth of the span) and returns the
    /// next one, so that consecutive calls over short spans do not start
    /// from scratch.
    pub fn solve(
        &self,
        t0: f64,
        y: &mut [f64],
        t1: f64,
        step: &mut f64,
        mut rate: impl FnMut(f64, &[f64], &mut [f64]),
        mut accepted: impl FnMut(f64, &[f64]),
    ) -> Result<(), IntegrationError> {
        let n = y.len();
        let mut t = t0;
        let mut k: Vec<Vec<f64>> = vec![vec![0.0; n]; 7];
        let mut stage = vec![0.0; n];
        let mut next = vec![0.0; n];
        rate(t, y, &mut k[0]);
        let span = t1 - t0;
        let mut h = if *step > 0.0 { *step } else { span / 100.0 };
        for _ in 0..self.max_steps {
            if t >= t1 {
                *step = h;
                return Ok(());
            }
            // The last step lands on t1 exactly; `step` keeps the untruncated size.
            let last = h >= t1 - t;
            let hk = if last { t1 - t } else { h };
            if hk <= 1e-14 * t.abs().max(1.0) {
                if last {
                    *step = h;
                    return Ok(());
                }
                return Err(IntegrationError::StepTooSmall { t });
            }
            for st in 1..7 {
                for i in 0..n {
                    stage[i] = y[i] + hk * (0..st).map(|j| A[st][j] * k[j][i]).sum::<f64>();
                }
                rate(t + C[st] * hk, &stage, &mut k[st]);
            }
            // k[6] was evaluated at the fifth-order solution (FSAL).
            next.copy_from_slice(&stage);
            let mut err2 = 0.0;
            for i in 0..n {
                let e = hk * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>();
                let scale = self.atol + self.rtol * y[i].abs().max(next[i].abs());
                err2 += (e / scale).powi(2);
            }
            let err = (err2 / n as f64).sqrt();
            if !err.is_finite() || next.iter().any(|x| !x.is_finite()) {
                if hk < 1e-12 {
                    return Err(IntegrationError::NonFinite { t });
                }
                h = hk * 0.2;
                continue;
            }
            if err <= 1.0 {
                t = if last { t1 } else { t + hk };
                y.copy_from_slice(&next);
                let (first, rest) = k.split_at_mut(6);
                first[0].copy_from_slice(&rest[0]);
                accepted(t, y);
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            h = if last && err <= 1.0 {
                h.max(hk * factor)
            } else {
                hk * factor
            };
        }
        Err(IntegrationError::TooManySteps {
            steps: self.max_steps,
            t,
        })
    }
}
