//! Forward-mode dual numbers `a + b ε` with `ε² = 0`.
//!
//! Evaluating a generated function on [`Dual`]s with inputs `xᵢ + dᵢ ε` gives
//! its value and, in the ε part, its exact directional derivative along `d`
//! (no truncation error, unlike a finite difference). The tube's exact
//! Hessian needs third derivatives of the dynamics contracted with weights,
//! `Σⱼ cⱼ ∂³fᵢ/∂zⱼ∂zₐ∂z_b`: that is the derivative of the generated Hessian
//! `∇²fᵢ` along `c`, one `Dual` evaluation per weighted row, so the
//! build-time engine need not emit the much larger third-derivative tensors.

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::Scalar;

/// A dual number `re + eps·ε` (`ε² = 0`): a value and one directional
/// derivative carried along with it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    /// The value.
    pub re: f64,
    /// The derivative along the seeded direction.
    pub eps: f64,
}

impl Dual {
    /// `re + eps·ε`.
    pub const fn new(re: f64, eps: f64) -> Self {
        Dual { re, eps }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline(always)]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.eps + o.eps)
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline(always)]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.eps - o.eps)
    }
}

impl Mul for Dual {
    type Output = Dual;
    #[inline(always)]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}

impl Div for Dual {
    type Output = Dual;
    #[inline(always)]
    fn div(self, o: Dual) -> Dual {
        let q = self.re / o.re;
        Dual::new(q, (self.eps - q * o.eps) / o.re)
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline(always)]
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.eps)
    }
}

impl Scalar for Dual {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Dual::new(x, 0.0)
    }
    #[inline(always)]
    fn sqr(self) -> Self {
        Dual::new(self.re * self.re, 2.0 * self.re * self.eps)
    }
    /// `(xⁿ)' = n xⁿ⁻¹ x'`; the value part is the `f64` evaluation.
    fn powi(self, n: i32) -> Self {
        let slope = if n == 0 {
            0.0
        } else {
            n as f64 * <f64 as Scalar>::powi(self.re, n - 1)
        };
        Dual::new(<f64 as Scalar>::powi(self.re, n), slope * self.eps)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual::new(r, self.eps / (2.0 * r))
    }
    #[inline(always)]
    fn sin(self) -> Self {
        Dual::new(libm::sin(self.re), libm::cos(self.re) * self.eps)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        Dual::new(libm::cos(self.re), -libm::sin(self.re) * self.eps)
    }
    /// The derivative of `|x|` is taken as `sign(x)` (0 at 0).
    #[inline(always)]
    fn abs(self) -> Self {
        let s = if self.re > 0.0 {
            1.0
        } else if self.re < 0.0 {
            -1.0
        } else {
            0.0
        };
        Dual::new(self.re.abs(), s * self.eps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A function of one variable through every operation, on any scalar.
    fn g<S: Scalar>(x: S) -> S {
        let c = S::from_f64(1.5);
        (x.sin() * x.cos() + x.sqr() / (c + x.abs())).powi(3) - x.powi(-2) + (c + x * x).sqrt()
    }

    #[test]
    fn derivative_matches_a_central_difference() {
        for x in [-2.0, -0.3, 0.4, 1.7] {
            let d = g(Dual::new(x, 1.0));
            assert_eq!(d.re, g(x), "value part is the f64 evaluation");
            let h = 1e-5;
            let fd = (g(x + h) - g(x - h)) / (2.0 * h);
            assert!(
                (d.eps - fd).abs() <= 1e-7 * fd.abs().max(1.0),
                "x = {x}: dual {} vs difference {fd}",
                d.eps
            );
        }
    }

    #[test]
    fn powi_has_the_power_rule() {
        for n in [-3, -1, 1, 2, 5] {
            let d = Dual::new(1.3, 1.0).powi(n);
            let exact = n as f64 * 1.3f64.powi(n - 1);
            assert!((d.eps - exact).abs() <= 1e-14 * exact.abs(), "n = {n}");
        }
        assert_eq!(Dual::new(2.0, 1.0).powi(0), Dual::new(1.0, 0.0));
    }
}
