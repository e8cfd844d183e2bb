use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A number the generated model functions can be evaluated on.
///
/// The operations are exactly the node kinds of the symbolic engine. For
/// `f64` they are the IEEE operations (`libm` for the elementary functions, so
/// that the tape interpreter and emitted code agree bit for bit on every
/// platform); for [`Interval`](crate::Interval) each returns an enclosure of
/// the exact range of the operation over its arguments.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// The value `x`, taken as exact.
    fn from_f64(x: f64) -> Self;
    /// `x²` (tighter than `x * x` on intervals: never negative).
    fn sqr(self) -> Self;
    /// `xⁿ` for an integer `n` (`n < 0` means `1 / x⁻ⁿ`).
    fn powi(self, n: i32) -> Self;
    /// `√x`.
    fn sqrt(self) -> Self;
    /// `sin x`.
    fn sin(self) -> Self;
    /// `cos x`.
    fn cos(self) -> Self;
    /// `|x|`.
    fn abs(self) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqr(self) -> Self {
        self * self
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        // Square-and-multiply rather than `f64::powi`, whose LLVM lowering
        // may differ between call sites; the tape interpreter and emitted
        // code must agree bit for bit.
        let mut base = self;
        let mut e = n.unsigned_abs();
        let mut acc = 1.0;
        while e > 0 {
            if e & 1 == 1 {
                acc *= base;
            }
            base *= base;
            e >>= 1;
        }
        if n < 0 { 1.0 / acc } else { acc }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        libm::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        libm::cos(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
}
