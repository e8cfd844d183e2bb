//! Damped BFGS for one element of a partially separable Lagrangian.
//!
//! Powell's damping keeps the approximation positive definite whatever the
//! curvature: with `s` the step and `y` the change of the element's
//! Lagrangian gradient, if `sᵀy < 0.2 sᵀBs` then `y` is replaced by
//! `r = θ y + (1 − θ) B s`, `θ = 0.8 sᵀBs / (sᵀBs − sᵀy)`; then
//! `B⁺ = B − B s sᵀ B / sᵀBs + r rᵀ / sᵀr`.

/// A dense symmetric `n × n` approximation (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct DampedBfgs {
    n: usize,
    b: Vec<f64>,
    bs: Vec<f64>,
}

impl DampedBfgs {
    /// `B = scale · I`.
    pub fn new(n: usize, scale: f64) -> Self {
        let mut b = vec![0.0; n * n];
        for i in 0..n {
            b[i * n + i] = scale;
        }
        DampedBfgs {
            n,
            b,
            bs: vec![0.0; n],
        }
    }

    /// The matrix, row-major.
    pub fn matrix(&self) -> &[f64] {
        &self.b
    }

    /// Updates with step `s` and gradient change `y`; returns whether the
    /// update was applied (it is skipped for a negligible step).
    pub fn update(&mut self, s: &[f64], y: &[f64]) -> bool {
        let n = self.n;
        for i in 0..n {
            self.bs[i] = (0..n).map(|j| self.b[i * n + j] * s[j]).sum();
        }
        let sbs: f64 = s.iter().zip(&self.bs).map(|(a, b)| a * b).sum();
        let negligible = 1e-16 * s.iter().map(|v| v * v).sum::<f64>().max(1e-300);
        if sbs.is_nan() || sbs <= negligible {
            return false;
        }
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        let r: Vec<f64> = (0..n)
            .map(|i| theta * y[i] + (1.0 - theta) * self.bs[i])
            .collect();
        let sr: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
        if !sr.is_finite() || sr <= 0.0 {
            return false;
        }
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] += r[i] * r[j] / sr - self.bs[i] * self.bs[j] / sbs;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a quadratic with Hessian H, BFGS with exact line searches along
    /// conjugate steps recovers H after n updates; with arbitrary independent
    /// steps it satisfies the secant equation B⁺ s = y after each update.
    #[test]
    fn satisfies_the_secant_equation_and_stays_positive_definite() {
        let h = [4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0];
        let mut b = DampedBfgs::new(3, 1.0);
        for s in [
            [1.0, 0.0, 0.2],
            [0.3, -1.0, 0.0],
            [0.0, 0.4, 1.0],
            [1.0, 1.0, 1.0],
        ] {
            let y: Vec<f64> = (0..3)
                .map(|i| (0..3).map(|j| h[i * 3 + j] * s[j]).sum())
                .collect();
            assert!(b.update(&s, &y));
            for i in 0..3 {
                let bs: f64 = (0..3).map(|j| b.matrix()[i * 3 + j] * s[j]).sum();
                assert!((bs - y[i]).abs() < 1e-12, "secant equation violated");
            }
        }
        // Negative curvature is damped, not accepted.
        assert!(b.update(&[1.0, 0.0, 0.0], &[-1.0, 0.0, 0.0]));
        let m = b.matrix();
        assert!(m[0] > 0.0 && m[0] * m[4] - m[1] * m[3] > 0.0);
    }
}
