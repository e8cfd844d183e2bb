//! Rigorous intervals with outward rounding, after IEEE 1788 (set-based
//! flavour, bare intervals).
//!
//! (About 600 lines in one file: the representation, its outward rounding
//! and the operations are one concept, each operation written against the
//! same invariants below.)
//!
//! An [`Interval`] `[lo, hi]` is the set of reals `{x : lo ≤ x ≤ hi}`. Bounds
//! may be infinite (`[-∞, 1]` is the half-line `x ≤ 1`; the infinities are not
//! members), and there is an empty interval. Every operation returns an
//! interval that contains the exact range of the real operation over its
//! arguments.
//!
//! # Representation
//!
//! `lo ≤ hi`, `lo < +∞` and `hi > −∞`, except for the empty set, stored as
//! `[+∞, −∞]`: then `lo()`/`hi()` are IEEE 1788's `inf`/`sup`, derived
//! equality treats all empty intervals alike, and hull, intersection and
//! containment need no special case. Arithmetic checks for it explicitly
//! (`+∞ + −∞` would be NaN).
//!
//! # Rounding
//!
//! Rust cannot portably switch the FPU to directed rounding, so each bound is
//! computed in the default round-to-nearest and then corrected by one step:
//! an error-free transformation tells on which side of the rounded result
//! `r` the exact value `v` lies, and if `v < r` the lower bound is
//! `r.next_down()`, if `v > r` the upper bound is `r.next_up()`. This yields
//! the *tightest* bounds, i.e. `v` rounded down and up.
//!
//! * `a + b`: Fast2Sum recovers the rounding error exactly.
//! * `a · b`, `a / b`, `√a`: the sign of `x·y − z` (the product against its
//!   rounding, the quotient `q` as `q·b − a`, the root `s` as `s·s − a`),
//!   computed with one fused multiply-add; near underflow the operands are
//!   first scaled by a power of two so that this sign is exact
//!   (`cmp_product`).
//! * Overflow: a finite exact value that rounded to `±∞` lies beyond `±MAX`,
//!   so the bound on the finite side is `±MAX`.
//!
//! Integer powers chain such rounded products; sine and cosine use `libm`
//! and widen its result by two ulps (see `Interval::trig`).

use core::cmp::Ordering;
use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::Scalar;

/// A closed interval `[lo, hi]` of reals with `f64` bounds, possibly
/// unbounded (`±∞` bounds, which are not members) or empty.
///
/// Every operation returns an interval containing the exact range of the
/// real operation over its arguments. `+`, `−`, `·`, `/`, `sqr`, `sqrt`,
/// `abs` and `recip` give the tightest such interval of doubles (computed in
/// round-to-nearest and corrected with error-free transformations; the FPU
/// rounding mode is never touched); `powi`, `sin` and `cos` may be a few ulps
/// wider.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

impl Interval {
    /// The empty set `∅`.
    pub const EMPTY: Interval = Interval {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    /// The whole real line `[−∞, +∞]`.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi] = {x ∈ ℝ : lo ≤ x ≤ hi}`; requires `lo ≤ hi`, `lo < +∞` and
    /// `hi > −∞` (checked in debug builds).
    pub const fn new(lo: f64, hi: f64) -> Self {
        debug_assert!(
            lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY,
            "Interval::new needs lo <= hi, lo < +inf and hi > -inf"
        );
        Interval { lo, hi }
    }

    /// The degenerate interval `[x, x]`; `x` must be finite.
    pub const fn point(x: f64) -> Self {
        Interval::new(x, x)
    }

    /// The lower bound `inf X` (`+∞` for the empty set).
    pub const fn lo(&self) -> f64 {
        self.lo
    }

    /// The upper bound `sup X` (`−∞` for the empty set).
    pub const fn hi(&self) -> f64 {
        self.hi
    }

    /// A midpoint `≈ (lo + hi) / 2`, always a member: `0` for the whole line,
    /// `±MAX` for a half-line, NaN for the empty set.
    pub fn mid(&self) -> f64 {
        if self.is_empty() {
            f64::NAN
        } else if self.lo == f64::NEG_INFINITY {
            if self.hi == f64::INFINITY {
                0.0
            } else {
                -f64::MAX
            }
        } else if self.hi == f64::INFINITY {
            f64::MAX
        } else {
            // Rounding is monotone, so both forms stay within [lo, hi]; the
            // second only serves when `lo + hi` overflows.
            let m = 0.5 * (self.lo + self.hi);
            if m.is_finite() {
                m
            } else {
                0.5 * self.lo + 0.5 * self.hi
            }
        }
    }

    /// The width `hi − lo`, rounded up (`+∞` if unbounded, NaN if empty).
    pub fn width(&self) -> f64 {
        if self.is_empty() {
            f64::NAN
        } else {
            Round::Up.bound(add_rn(self.hi, -self.lo))
        }
    }

    /// Whether this is the empty set.
    pub const fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    /// Whether the real `x` is a member, `lo ≤ x ≤ hi` (false for infinite or
    /// NaN `x`).
    pub fn contains(&self, x: f64) -> bool {
        x.is_finite() && self.lo <= x && x <= self.hi
    }

    /// Whether `other ⊆ self` (the empty set is a subset of every interval).
    pub fn contains_interval(&self, other: &Interval) -> bool {
        other.is_empty() || (self.lo <= other.lo && other.hi <= self.hi)
    }

    /// The interval hull `[min(lo₁, lo₂), max(hi₁, hi₂)]`, the smallest
    /// interval containing both.
    pub fn hull(self, other: Interval) -> Self {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The intersection `[max(lo₁, lo₂), min(hi₁, hi₂)]`, or `∅`.
    pub fn intersect(self, other: Interval) -> Self {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval::EMPTY
        }
    }

    /// The reciprocal `{1/x : x ∈ X, x ≠ 0}`, i.e. `[1, 1] / X` (so
    /// `1/[0, 2] = [0.5, +∞]` and `1/[0, 0] = ∅`).
    pub fn recip(self) -> Self {
        Interval::point(1.0) / self
    }

    /// `Xⁿ` for `n ≥ 0` (`X⁰ = [1, 1]` unless `X` is empty), with the
    /// multiplications of `<f64 as Scalar>::powi`, each rounded outwards.
    fn pown_unsigned(self, n: u32) -> Self {
        if self.is_empty() {
            Interval::EMPTY
        } else if n.is_multiple_of(2) {
            // Even powers depend on |x| only and grow with it.
            let m = self.abs();
            Interval {
                lo: pow_nonneg(m.lo, n, Round::Down),
                hi: pow_nonneg(m.hi, n, Round::Up),
            }
        } else {
            // Odd powers are increasing.
            Interval {
                lo: pow_signed(self.lo, n, Round::Down),
                hi: pow_signed(self.hi, n, Round::Up),
            }
        }
    }

    /// The range of `f` = `libm::sin` (with `peak = 1`) or `libm::cos`
    /// (`peak = 0`) over `self`.
    ///
    /// Both functions are monotone between consecutive multiples `jπ/2`, have
    /// their maxima `1` at `j ≡ peak` and their minima `−1` at
    /// `j ≡ peak + 2 (mod 4)`. The range is therefore spanned by the values
    /// at the two endpoints, plus `±1` for each extremum strictly inside.
    fn trig(self, f: fn(f64) -> f64, peak: i64) -> Self {
        const UNIT: Interval = Interval { lo: -1.0, hi: 1.0 };
        if self.is_empty() {
            return Interval::EMPTY;
        }
        // Above 2^53 a double's neighbours are over π/2 apart, so nothing
        // tighter than [-1, 1] is to be had (this also catches infinities).
        if !(self.lo.abs() < TRIG_LIMIT && self.hi.abs() < TRIG_LIMIT) {
            return UNIT;
        }
        // The multiples jπ/2 in (lo, hi] are those with
        // floor(lo/(π/2)) < j ≤ floor(hi/(π/2)). Dividing by the enclosure
        // of π/2 with outward rounding can only widen this range of j; any
        // ambiguity thus includes the extremum, never loses one.
        let first = (Interval::point(self.lo) / HALF_PI).lo.floor() as i64 + 1;
        let last = (Interval::point(self.hi) / HALF_PI).hi.floor() as i64;

        // libm's sin and cos (ports of musl/FreeBSD msun, with an accurate
        // argument reduction for every input) are documented to err by less
        // than 1 ulp. One step outwards covers an error below one ulp of the
        // exact value; at a power of two, where the ulp below is half the ulp
        // above, an error below one ulp of the computed value can span two
        // steps. Two steps cover either reading.
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = a.min(b).next_down().next_down();
        let mut hi = a.max(b).next_up().next_up();
        // Four consecutive j take every residue mod 4: an interval of width
        // ≥ 2π gets [-1, 1] here.
        for j in (first..=last).take(4) {
            match (j - peak).rem_euclid(4) {
                0 => hi = 1.0,
                2 => lo = -1.0,
                _ => {}
            }
        }
        Interval {
            lo: lo.max(-1.0),
            hi: hi.min(1.0),
        }
    }
}

/// `π ∈ [PI_LO, PI_HI]`: `PI_LO` = `core::f64::consts::PI` =
/// 3.141592653589793 = `0x1.921fb54442d18p1`, the double nearest π, lies
/// below π (π = `0x1.921fb54442d18469…p1`); `PI_HI` is the next double up.
const PI_LO: f64 = core::f64::consts::PI;
/// See `PI_LO`.
const PI_HI: f64 = PI_LO.next_up();
/// An enclosure of `π/2` (halving is exact).
const HALF_PI: Interval = Interval {
    lo: PI_LO / 2.0,
    hi: PI_HI / 2.0,
};
/// Arguments of `sin`/`cos` at or beyond this magnitude give `[-1, 1]`.
const TRIG_LIMIT: f64 = pow2(53);

impl Neg for Interval {
    type Output = Interval;
    /// `−X = [−hi, −lo]` (exact).
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Add for Interval {
    type Output = Interval;
    /// `X + Y = [lo₁ + lo₂, hi₁ + hi₂]`, rounded outwards.
    fn add(self, rhs: Interval) -> Interval {
        if self.is_empty() || rhs.is_empty() {
            return Interval::EMPTY;
        }
        Interval {
            lo: Round::Down.bound(add_rn(self.lo, rhs.lo)),
            hi: Round::Up.bound(add_rn(self.hi, rhs.hi)),
        }
    }
}

impl Sub for Interval {
    type Output = Interval;
    /// `X − Y = X + (−Y) = [lo₁ − hi₂, hi₁ − lo₂]`, rounded outwards.
    fn sub(self, rhs: Interval) -> Interval {
        self + -rhs
    }
}

impl Mul for Interval {
    type Output = Interval;
    /// `X · Y = [min, max]` of the four products of bounds, rounded
    /// outwards, with `0 · ±∞ = 0` (IEEE 1788: `[0, 0] · [−∞, +∞] = [0, 0]`).
    fn mul(self, rhs: Interval) -> Interval {
        if self.is_empty() || rhs.is_empty() {
            return Interval::EMPTY;
        }
        let mut result = Interval::EMPTY;
        for (a, b) in [
            (self.lo, rhs.lo),
            (self.lo, rhs.hi),
            (self.hi, rhs.lo),
            (self.hi, rhs.hi),
        ] {
            let p = mul_rn(a, b);
            result.lo = result.lo.min(Round::Down.bound(p));
            result.hi = result.hi.max(Round::Up.bound(p));
        }
        result
    }
}

impl Div for Interval {
    type Output = Interval;
    /// `X / Y`: the hull of `{x/y : x ∈ X, y ∈ Y, y ≠ 0}` (IEEE 1788 `div`),
    /// rounded outwards. `X / [0, 0] = ∅`; a divisor with `0` as a bound
    /// gives a half-line, one with `0` inside gives `[−∞, +∞]` (unless
    /// `X = [0, 0]`, whose quotient is `[0, 0]`).
    fn div(self, rhs: Interval) -> Interval {
        let (a, b, c, d) = (self.lo, self.hi, rhs.lo, rhs.hi);
        if self.is_empty() || rhs.is_empty() || (c == 0.0 && d == 0.0) {
            return Interval::EMPTY;
        }
        if a == 0.0 && b == 0.0 {
            return Interval::point(0.0);
        }
        // No case divides by a zero bound or ∞ by ∞.
        let q = |x: f64, y: f64, r: Round| r.bound(div_rn(x, y));
        let (lo, hi) = if c > 0.0 {
            if a >= 0.0 {
                (q(a, d, Round::Down), q(b, c, Round::Up))
            } else if b <= 0.0 {
                (q(a, c, Round::Down), q(b, d, Round::Up))
            } else {
                (q(a, c, Round::Down), q(b, c, Round::Up))
            }
        } else if d < 0.0 {
            if a >= 0.0 {
                (q(b, d, Round::Down), q(a, c, Round::Up))
            } else if b <= 0.0 {
                (q(b, c, Round::Down), q(a, d, Round::Up))
            } else {
                (q(b, d, Round::Down), q(a, d, Round::Up))
            }
        } else if c == 0.0 {
            // Y = [0, d], d > 0: the quotients of y → 0⁺ run off to ±∞.
            if a >= 0.0 {
                (q(a, d, Round::Down), f64::INFINITY)
            } else if b <= 0.0 {
                (f64::NEG_INFINITY, q(b, d, Round::Up))
            } else {
                return Interval::ENTIRE;
            }
        } else if d == 0.0 {
            // Y = [c, 0], c < 0.
            if a >= 0.0 {
                (f64::NEG_INFINITY, q(a, c, Round::Up))
            } else if b <= 0.0 {
                (q(b, c, Round::Down), f64::INFINITY)
            } else {
                return Interval::ENTIRE;
            }
        } else {
            // c < 0 < d.
            return Interval::ENTIRE;
        };
        Interval { lo, hi }
    }
}

impl Scalar for Interval {
    /// The point interval `[x, x]`.
    fn from_f64(x: f64) -> Self {
        Interval::point(x)
    }

    /// `X² = {x² : x ∈ X} = [mig(X)², mag(X)²]` (never negative).
    fn sqr(self) -> Self {
        if self.is_empty() {
            return Interval::EMPTY;
        }
        let m = self.abs();
        Interval {
            lo: Round::Down.bound(mul_rn(m.lo, m.lo)),
            hi: Round::Up.bound(mul_rn(m.hi, m.hi)),
        }
    }

    /// `Xⁿ = {xⁿ : x ∈ X, x ≠ 0 if n < 0}` (IEEE 1788 `pown`): monotone for
    /// odd `n`, a function of `|x|` for even `n`; `X⁰ = [1, 1]`,
    /// `X⁻ⁿ = 1 / Xⁿ`.
    fn powi(self, n: i32) -> Self {
        let m = n.unsigned_abs();
        if n >= 0 {
            return self.pown_unsigned(m);
        }
        // Power first, then reciprocal, like `f64`'s powi: the interval then
        // contains the floating-point value at each of its points too.
        let base = if m.is_multiple_of(2) {
            self.abs()
        } else {
            self
        };
        let power = base.pown_unsigned(m);
        let result = power.recip();
        if power.lo.abs() < f64::MAX && power.hi.abs() < f64::MAX {
            return result;
        }
        // Where |x|ⁿ overflowed (or is unbounded), 1/MAX is all the
        // reciprocal knows of 1/|x|ⁿ; (1/x)ⁿ, just as rigorous, underflows
        // gracefully instead.
        result.intersect(base.recip().pown_unsigned(m))
    }

    /// `√X = {√x : x ∈ X, x ≥ 0}`: the negative part is cut off
    /// (`√[−1, 4] = [0, 2]`, `√[−2, −1] = ∅`).
    fn sqrt(self) -> Self {
        if self.is_empty() || self.hi < 0.0 {
            return Interval::EMPTY;
        }
        Interval {
            lo: Round::Down.bound(sqrt_rn(self.lo.max(0.0))),
            hi: Round::Up.bound(sqrt_rn(self.hi)),
        }
    }

    /// `sin X`, a subset of `[−1, 1]`; `[−1, 1]` if `X` spans a period or is
    /// unbounded.
    fn sin(self) -> Self {
        self.trig(libm::sin, 1)
    }

    /// `cos X`, a subset of `[−1, 1]`; `[−1, 1]` if `X` spans a period or is
    /// unbounded.
    fn cos(self) -> Self {
        self.trig(libm::cos, 0)
    }

    /// `|X| = {|x| : x ∈ X}` (exact).
    fn abs(self) -> Self {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval {
                lo: 0.0,
                hi: self.hi.max(-self.lo),
            }
        }
    }
}

/// A direction of rounding.
#[derive(Clone, Copy)]
enum Round {
    Down,
    Up,
}

impl Round {
    fn opposite(self) -> Round {
        match self {
            Round::Down => Round::Up,
            Round::Up => Round::Down,
        }
    }

    /// The exact value `v` rounded in this direction, from `(r, v.cmp(r))`
    /// where `r` is `v` rounded to nearest (or the `±∞` it overflowed to).
    fn bound(self, (r, v_vs_r): (f64, Ordering)) -> f64 {
        match (self, v_vs_r) {
            (Round::Down, Ordering::Less) => r.next_down(),
            (Round::Up, Ordering::Greater) => r.next_up(),
            _ => r,
        }
    }
}

/// `(r, v.cmp(r))` for an exact value `v` that rounded to the infinity `r`:
/// exact if an operand was infinite, else `v` is a finite overflow.
fn overflowed(r: f64, finite_operands: bool) -> (f64, Ordering) {
    let v_vs_r = if !finite_operands {
        Ordering::Equal
    } else if r > 0.0 {
        Ordering::Less
    } else {
        Ordering::Greater
    };
    (r, v_vs_r)
}

/// `a + b` rounded to nearest, and how the exact sum compares with it. Not
/// for `+∞ + −∞`.
fn add_rn(a: f64, b: f64) -> (f64, Ordering) {
    let s = a + b;
    if s.is_infinite() {
        return overflowed(s, a.is_finite() && b.is_finite());
    }
    // Fast2Sum: for |big| ≥ |small|, `s − big` is exact and so is the error
    // `(a + b) − s = small − (s − big)` (subnormals included: addition never
    // underflows).
    let (big, small) = if a.abs() >= b.abs() { (a, b) } else { (b, a) };
    (s, sign(small - (s - big)))
}

/// `a · b` rounded to nearest, and how the exact product compares with it;
/// `0 · ±∞ = 0`.
fn mul_rn(a: f64, b: f64) -> (f64, Ordering) {
    if a == 0.0 || b == 0.0 {
        return (0.0, Ordering::Equal);
    }
    let p = a * b;
    if p.is_infinite() {
        return overflowed(p, a.is_finite() && b.is_finite());
    }
    (p, cmp_product(a, b, p))
}

/// `a / b` rounded to nearest, and how the exact quotient compares with it;
/// `b ≠ 0`, not both infinite, and `x / ±∞ = 0` for finite `x`.
fn div_rn(a: f64, b: f64) -> (f64, Ordering) {
    let q = a / b;
    if q.is_infinite() {
        return overflowed(q, a.is_finite());
    }
    if b.is_infinite() {
        return (q, Ordering::Equal);
    }
    // a/b > q ⟺ a > q·b for b > 0, and a < q·b for b < 0.
    let qb_vs_a = cmp_product(q, b, a);
    (q, if b > 0.0 { qb_vs_a.reverse() } else { qb_vs_a })
}

/// `√a` rounded to nearest, and how the exact root compares with it; `a ≥ 0`.
fn sqrt_rn(a: f64) -> (f64, Ordering) {
    let s = a.sqrt();
    if a.is_infinite() {
        return (s, Ordering::Equal);
    }
    // √a > s ⟺ a > s².
    (s, cmp_product(s, s, a).reverse())
}

/// Products below this are near enough to underflow for `cmp_product` to
/// rescale.
const TINY_PRODUCT: f64 = pow2(-967);
/// `2^537`; applied twice it scales by `2^1074`, beyond one double's range.
const SCALE: f64 = pow2(537);

/// How the exact product `x·y` compares with `z`, for finite `x`, `y`, `z`
/// with `z` zero or within a factor 2 of `x·y` (a rounded product, or the
/// dividend or radicand that a rounded quotient or root came from).
fn cmp_product(x: f64, y: f64, z: f64) -> Ordering {
    // The fma rounds x·y − z once, and rounding keeps the sign unless the
    // exact value is nonzero but below the least subnormal 2^-1074. Write
    // each double as an integer times its last-place weight `lsb`
    // (≥ 2^-1074): x·y − z is then a multiple of min(lsb(x)·lsb(y), lsb(z)),
    // and lsb(x) ≥ 2^-52 |x| / 2, so lsb(x)·lsb(y) ≥ 2^-1074 whenever
    // |x·y| ≥ 2^-968, which the rounded product ≥ 2^-967 guarantees.
    if x == 0.0 || y == 0.0 || (x * y).abs() >= TINY_PRODUCT {
        return sign(x.mul_add(y, -z));
    }
    // Otherwise the smaller factor is below 2^-483. Scaling it and z by
    // 2^1074 (exact: scaling up by a power of two never rounds, and nothing
    // overflows) makes its lsb ≥ 1 and leaves the sign unchanged.
    let (small, big) = if x.abs() <= y.abs() { (x, y) } else { (y, x) };
    sign((small * SCALE * SCALE).mul_add(big, -(z * SCALE * SCALE)))
}

/// The sign of `x` as an ordering against zero (`−0 = 0`).
fn sign(x: f64) -> Ordering {
    x.partial_cmp(&0.0)
        .expect("residuals of finite operands are not NaN")
}

/// `vⁿ` for `v ≥ 0`, rounded in direction `r`: `<f64 as Scalar>::powi`'s
/// square-and-multiply with every product rounded the same way. All
/// partial results are nonnegative, where multiplication is monotone, so
/// the result bounds the exact power (and the round-to-nearest chain).
fn pow_nonneg(v: f64, n: u32, r: Round) -> f64 {
    let mut base = v;
    let mut e = n;
    let mut acc = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            acc = r.bound(mul_rn(acc, base));
        }
        base = r.bound(mul_rn(base, base));
        e >>= 1;
    }
    acc
}

/// `vⁿ` for odd `n`, rounded in direction `r`: `−|v|ⁿ` for negative `v`.
fn pow_signed(v: f64, n: u32, r: Round) -> f64 {
    if v < 0.0 {
        -pow_nonneg(-v, n, r.opposite())
    } else {
        pow_nonneg(v, n, r)
    }
}

/// `2^e` for a normal exponent `−1022 ≤ e ≤ 1023`.
const fn pow2(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}
