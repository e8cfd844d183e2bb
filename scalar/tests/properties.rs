//! Property tests: `+`, `·`, `/` and `√` of doubles give exactly the
//! directed roundings of the exact result (checked in exact integer
//! arithmetic, over the whole range including subnormals and overflow), and
//! interval operations contain their pointwise results.

use core::cmp::{Ordering, Reverse};

use proptest::prelude::*;
use vitrum_scalar::{Interval, Scalar};

/// A dyadic rational `m · 2^e`, exactly.
type Dyadic = (i128, i32);

/// A finite double as a dyadic, with `m` odd (or zero).
fn dyadic(x: f64) -> Dyadic {
    assert!(x.is_finite());
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = i128::from(bits & ((1 << 52) - 1));
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, biased - 1075)
    };
    let m = if x < 0.0 { -m } else { m };
    normalized((m, e))
}

/// The same number with the trailing zero bits of `m` moved into `e`.
fn normalized((m, e): Dyadic) -> Dyadic {
    if m == 0 {
        return (0, 0);
    }
    let tz = m.trailing_zeros();
    (m >> tz, e + tz as i32)
}

fn product((m1, e1): Dyadic, (m2, e2): Dyadic) -> Dyadic {
    normalized((m1.checked_mul(m2).expect("product fits"), e1 + e2))
}

fn negated((m, e): Dyadic) -> Dyadic {
    (-m, e)
}

/// `|x| < 2^top(x)` and `|x| ≥ 2^(top(x) − 1)` for nonzero `x`.
fn top((m, e): Dyadic) -> i32 {
    e + (128 - m.unsigned_abs().leading_zeros()) as i32
}

/// The sign of the exact sum of a few dyadics.
fn sign_of_sum(mut terms: Vec<Dyadic>) -> Ordering {
    loop {
        terms.retain(|t| t.0 != 0);
        terms.sort_by_key(|&t| Reverse(top(t)));
        match terms[..] {
            [] => return Ordering::Equal,
            [(m, _)] => return m.cmp(&0),
            _ => {}
        }
        // The others add up to less than (n − 1)·2^top(second) ≤
        // 2^(top(second) + 2), and the largest is at least 2^(top(first) − 1).
        assert!(terms.len() <= 5);
        if top(terms[0]) > top(terms[1]) + 2 {
            return terms[0].0.cmp(&0);
        }
        // Else the two largest are within a few bits of each other and
        // their exact sum fits: replace them by it.
        let (a, b) = (terms.remove(0), terms.remove(0));
        let e = a.1.min(b.1);
        let shifted = |(m, f): Dyadic| {
            let d = (f - e) as u32;
            assert!(
                m.unsigned_abs().leading_zeros() > d + 1,
                "aligned term fits"
            );
            m << d
        };
        terms.push(normalized((shifted(a) + shifted(b), e)));
    }
}

/// Checks that `[lo, hi]` is the exact value `v` rounded down and up, where
/// `sign_vs(x)` is the sign of `v − x`: `lo ≤ v ≤ hi`, `lo = hi` exactly when
/// `v` is a double, else `hi = lo.next_up()`. Infinite bounds (an overflow
/// beyond `±MAX`) count as satisfied and are checked by the tightness.
fn assert_tightest(
    lo: f64,
    hi: f64,
    sign_vs: impl Fn(f64) -> Ordering,
) -> Result<(), TestCaseError> {
    let below = |x: f64| x == f64::NEG_INFINITY || sign_vs(x) != Ordering::Less;
    let above = |x: f64| x == f64::INFINITY || sign_vs(x) != Ordering::Greater;
    prop_assert!(
        below(lo) && above(hi),
        "[{lo:e}, {hi:e}] misses the exact value"
    );
    if lo == hi {
        prop_assert!(sign_vs(lo) == Ordering::Equal, "{lo:e} claimed exact");
    } else {
        prop_assert!(hi == lo.next_up(), "[{lo:e}, {hi:e}] is not tight");
    }
    Ok(())
}

/// Any finite double, all binades (and subnormals) equally likely.
fn finite() -> impl Strategy<Value = f64> {
    (any::<bool>(), 0u64..2047, any::<u64>()).prop_map(|(negative, biased, fraction)| {
        f64::from_bits(u64::from(negative) << 63 | biased << 52 | fraction >> 12)
    })
}

/// A double about `2^k` times `x`.
fn scaled(x: f64, k: i32, fraction: f64) -> f64 {
    let exponent = libm::ilogb(x) + k;
    libm::scalbn(1.0 + fraction, exponent)
}

/// Pairs `(x, y)` with `y ≈ 2^k · x` for `k` in `ks`, random signs.
fn pairs(ks: core::ops::Range<i32>) -> impl Strategy<Value = (f64, f64)> {
    (finite(), ks, 0.0..1.0, any::<bool>())
        .prop_filter("nonzero", |(x, ..)| *x != 0.0)
        .prop_map(|(x, k, f, negative)| {
            let y = scaled(x, k, f);
            (x, if negative { -y } else { y })
        })
        .prop_filter("finite", |(_, y)| y.is_finite())
}

/// An interval with bounds in `[-1e6, 1e6]`.
fn interval() -> impl Strategy<Value = Interval> {
    (-1e6..1e6, -1e6..1e6).prop_map(|(a, b): (f64, f64)| Interval::new(a.min(b), a.max(b)))
}

/// The point `lo + t·(hi − lo)` of `x`, for `t ∈ [0, 1]`.
fn at(x: Interval, t: f64) -> f64 {
    (x.lo() + t * (x.hi() - x.lo())).clamp(x.lo(), x.hi())
}

fn point_op(x: f64, y: f64, op: fn(Interval, Interval) -> Interval) -> Interval {
    op(Interval::point(x), Interval::point(y))
}

fn check_sum(x: f64, y: f64) -> Result<(), TestCaseError> {
    let r = point_op(x, y, |a, b| a + b);
    assert_tightest(r.lo(), r.hi(), |s| {
        sign_of_sum(vec![dyadic(x), dyadic(y), negated(dyadic(s))])
    })
}

fn check_product(x: f64, y: f64) -> Result<(), TestCaseError> {
    let r = point_op(x, y, |a, b| a * b);
    let xy = product(dyadic(x), dyadic(y));
    assert_tightest(r.lo(), r.hi(), |p| {
        sign_of_sum(vec![xy, negated(dyadic(p))])
    })
}

fn check_quotient(x: f64, y: f64) -> Result<(), TestCaseError> {
    prop_assume!(y != 0.0);
    let r = point_op(x, y, |a, b| a / b);
    // x/y − q has the sign of (x − q·y)·sign(y).
    let sign_y = if y > 0.0 {
        Ordering::Greater
    } else {
        Ordering::Less
    };
    assert_tightest(r.lo(), r.hi(), |q| {
        let s = sign_of_sum(vec![dyadic(x), negated(product(dyadic(q), dyadic(y)))]);
        if sign_y == Ordering::Less {
            s.reverse()
        } else {
            s
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn sums_are_tightest(x in finite(), y in finite()) {
        check_sum(x, y)?;
    }

    #[test]
    fn sums_of_near_magnitudes_are_tightest((x, y) in pairs(-120..120)) {
        check_sum(x, y)?;
    }

    #[test]
    fn products_are_tightest(x in finite(), y in finite()) {
        check_product(x, y)?;
    }

    /// Products from 2^-1180 to 2^-940: subnormal or just above, where the
    /// fma residual alone would underflow.
    #[test]
    fn products_near_underflow_are_tightest(x in finite(), k in -1180i32..-940, f in 0.0..1.0) {
        prop_assume!(x != 0.0);
        let y = libm::scalbn(1.0 + f, k - libm::ilogb(x));
        prop_assume!(y.is_finite());
        check_product(x, y)?;
    }

    #[test]
    fn quotients_are_tightest(x in finite(), y in finite()) {
        check_quotient(x, y)?;
    }

    /// Quotients from 2^-1180 to 2^-940.
    #[test]
    fn quotients_near_underflow_are_tightest((y, x) in pairs(-1180..-940)) {
        check_quotient(x, y)?;
    }

    #[test]
    fn roots_are_tightest(x in finite()) {
        let x = x.abs();
        let r = Interval::point(x).sqrt();
        let a = dyadic(x);
        assert_tightest(r.lo(), r.hi(), |s| {
            let ss = product(dyadic(s), dyadic(s));
            sign_of_sum(vec![a, negated(ss)])
        })?;
    }

    #[test]
    fn bounds_contain_their_rounded_combinations(a in interval(), b in interval()) {
        let sum = a + b;
        prop_assert!(sum.contains(a.lo() + b.lo()) && sum.contains(a.hi() + b.hi()));
        prop_assert!(sum.lo() >= (a.lo() + b.lo()).next_down());
        prop_assert!(sum.hi() <= (a.hi() + b.hi()).next_up());
        let difference = a - b;
        prop_assert!(difference.contains(a.lo() - b.hi()) && difference.contains(a.hi() - b.lo()));
        let prod = a * b;
        for (x, y) in [(a.lo(), b.lo()), (a.lo(), b.hi()), (a.hi(), b.lo()), (a.hi(), b.hi())] {
            prop_assert!(prod.contains(x * y));
        }
    }

    #[test]
    fn operations_contain_pointwise_results(
        a in interval(), b in interval(), s in 0.0..=1.0, t in 0.0..=1.0, n in -5i32..=5
    ) {
        let (x, y) = (at(a, s), at(b, t));
        prop_assert!((a + b).contains(x + y));
        prop_assert!((a - b).contains(x - y));
        prop_assert!((a * b).contains(x * y));
        if y != 0.0 {
            prop_assert!((a / b).contains(x / y));
        }
        prop_assert!(a.sqr().contains(Scalar::sqr(x)));
        prop_assert!(a.sqr().lo() >= 0.0);
        if x != 0.0 {
            prop_assert!(a.powi(n).contains(Scalar::powi(x, n)));
        }
        prop_assert!(a.abs().sqrt().contains(Scalar::sqrt(x.abs())));
        prop_assert!(a.sin().contains(Scalar::sin(x)));
        prop_assert!(a.cos().contains(Scalar::cos(x)));
    }

    #[test]
    fn lattice_laws(a in interval(), b in interval()) {
        let hull = a.hull(b);
        prop_assert!(hull.contains_interval(&a) && hull.contains_interval(&b));
        let meet = a.intersect(b);
        prop_assert!(a.contains_interval(&meet) && b.contains_interval(&meet));
        prop_assert_eq!(meet.is_empty(), a.hi() < b.lo() || b.hi() < a.lo());
        prop_assert!(a.contains(a.mid()));
        prop_assert!(a.width() >= a.hi() - a.lo());
        prop_assert_eq!(-(-a), a);
        prop_assert_eq!(a - b, a + -b);
    }
}

#[test]
fn empty_and_unbounded() {
    let e = Interval::EMPTY;
    let x = Interval::new(1.0, 2.0);
    assert!(e.is_empty() && !Interval::ENTIRE.is_empty());
    for r in [
        e + x,
        x - e,
        e * x,
        x / e,
        e.sqr(),
        e.powi(0),
        e.sqrt(),
        e.sin(),
        e.cos(),
        e.abs(),
        -e,
    ] {
        assert!(r.is_empty(), "{r:?}");
    }
    assert_eq!(e.hull(x), x);
    assert!(x.contains_interval(&e) && !e.contains_interval(&x));
    assert!(e.mid().is_nan() && e.width().is_nan());
    assert_eq!(Interval::ENTIRE.mid(), 0.0);
    assert_eq!(Interval::new(1.0, f64::INFINITY).mid(), f64::MAX);
    assert!(!Interval::ENTIRE.contains(f64::INFINITY));
    assert_eq!(
        Interval::point(0.0) * Interval::ENTIRE,
        Interval::point(0.0)
    );
    assert_eq!(Interval::new(-1.0, 4.0).sqrt(), Interval::new(0.0, 2.0));
    assert_eq!(Interval::ENTIRE.sin(), Interval::new(-1.0, 1.0));
}
