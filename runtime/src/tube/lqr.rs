//! Time-varying LQR gains along a nominal trajectory, the feedback of the
//! robust OCP's initial guess.
//!
//! Along samples `s_j` of a trajectory (one per integrator step), with
//! `A(t) = ∂f/∂s` interpolated linearly between samples, the Riccati ODE
//! `−Ṗ = AᵀP + PA − P G R⁻¹ Gᵀ P + W`, `P(T) = W_T`, is integrated backwards
//! by RK4; each interval gets the gain `K = −R⁻¹GᵀP` at its first sample. W,
//! R, W_T are diagonal.

use crate::Model;

/// RK4 substeps of the Riccati ODE per sample interval: its fastest modes
/// are twice the closed loop's, which with weights that make the feedback
/// strong enough for the tube exceed what one RK4 step per sample keeps
/// stable.
const RICCATI_SUBSTEPS: usize = 10;

/// Diagonal LQR weights.
#[derive(Clone, Debug, PartialEq)]
pub struct LqrWeights {
    /// W (NS).
    pub state: Vec<f64>,
    /// R (NQ).
    pub input: Vec<f64>,
    /// W_T (NS).
    pub terminal: Vec<f64>,
}

/// Per interval, the gain K (NQ × NS, row-major) at its first sample; `samples`
/// holds `intervals · steps_per_interval + 1` states, `dt` apart.
pub fn lqr_gains<M: Model>(
    model: &M,
    samples: &[Vec<f64>],
    dt: f64,
    steps_per_interval: usize,
    weights: &LqrWeights,
) -> Vec<Vec<f64>> {
    let (n, m) = (model.ns(), model.nq());
    let u0 = n - m;
    let jac = |s: &[f64]| {
        let mut a = vec![0.0; n * n];
        model.jac_s(s, &vec![0.0; model.nw()], &mut a);
        a
    };
    // −Ṗ as a function of P and A.
    let rate = |p: &[f64], a: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut v: f64 = (0..n)
                    .map(|k| a[k * n + i] * p[k * n + j] + p[i * n + k] * a[k * n + j])
                    .sum();
                // P G R⁻¹ Gᵀ P: G selects the u rows.
                v -= (0..m)
                    .map(|c| p[i * n + u0 + c] * p[(u0 + c) * n + j] / weights.input[c])
                    .sum::<f64>();
                if i == j {
                    v += weights.state[i];
                }
                out[i * n + j] = v;
            }
        }
        out
    };
    let mut p: Vec<f64> = (0..n * n)
        .map(|k| {
            if k % (n + 1) == 0 {
                weights.terminal[k / n]
            } else {
                0.0
            }
        })
        .collect();
    let last = samples.len() - 1;
    let mut gains = vec![Vec::new(); last / steps_per_interval];
    let gain = |p: &[f64]| -> Vec<f64> {
        let mut k = vec![0.0; m * n];
        for c in 0..m {
            for j in 0..n {
                k[c * n + j] = -p[(u0 + c) * n + j] / weights.input[c];
            }
        }
        k
    };
    let mut a1 = jac(&samples[last]);
    let h = dt / RICCATI_SUBSTEPS as f64;
    for j in (0..last).rev() {
        let a0 = jac(&samples[j]);
        // A at fraction τ of the way from sample j to j + 1.
        let at =
            |tau: f64| -> Vec<f64> { a0.iter().zip(&a1).map(|(x, y)| x + tau * (y - x)).collect() };
        let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        // Backwards in time: dP/d(−t) = rate.
        for sub in (0..RICCATI_SUBSTEPS).rev() {
            let (end, start) = (
                (sub + 1) as f64 / RICCATI_SUBSTEPS as f64,
                sub as f64 / RICCATI_SUBSTEPS as f64,
            );
            let mid = at(0.5 * (start + end));
            let k1 = rate(&p, &at(end));
            let k2 = rate(&add(&p, &k1, h / 2.0), &mid);
            let k3 = rate(&add(&p, &k2, h / 2.0), &mid);
            let k4 = rate(&add(&p, &k3, h), &at(start));
            for i in 0..n * n {
                p[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        a1 = a0;
        if j % steps_per_interval == 0 {
            gains[j / steps_per_interval] = gain(&p);
        }
    }
    gains
}
