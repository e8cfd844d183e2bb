//! Containment by dense sampling: for random boxes and points inside them,
//! the interval result must contain the `f64` result at the point.
//!
//! The `f64` value is itself rounded, so this checks more than containment of
//! the exact value: it holds because each interval bound is the exact result
//! rounded outwards (so it brackets the round-to-nearest one), `sin`/`cos`
//! widen `libm`'s value by more than `libm`'s error, and `powi` mirrors the
//! `f64` multiplication chain. By the same argument it carries over to whole
//! expressions, which the last tests check.

use core::f64::consts::FRAC_PI_2;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vitrum_scalar::{Interval, Scalar};

/// Boxes per operation; each gets `POINTS` points.
const BOXES: usize = 100_000;
const POINTS: usize = 3;

/// A random box, of one of several kinds.
fn random_box(rng: &mut ChaCha8Rng) -> Interval {
    match rng.random_range(0..7) {
        // Around [-3, 3].
        0 => {
            let c = rng.random_range(-3.0..3.0);
            let r = rng.random_range(0.0..1.5);
            Interval::new(c - r, c + r)
        }
        // A few ulps wide, over a range of magnitudes.
        1 => {
            let lo = rng.random_range(-3.0..3.0) * 10f64.powi(rng.random_range(-8..9));
            let mut hi = lo;
            for _ in 0..rng.random_range(0..9) {
                hi = hi.next_up();
            }
            Interval::new(lo, hi)
        }
        // Straddling zero.
        2 => Interval::new(-rng.random_range(0.0..2.0), rng.random_range(0.0..2.0)),
        // Wide, with magnitudes from 2^-20 to 2^20.
        3 => {
            let c = rng.random_range(-1.0..1.0) * 2f64.powi(rng.random_range(-20..21));
            let r = c.abs() * rng.random_range(0.0..10.0);
            Interval::new(c - r, c + r)
        }
        // Near a multiple of π/2.
        4 => near_half_pi_multiple(rng),
        // A point.
        5 => Interval::point(rng.random_range(-3.0..3.0)),
        // Touching zero from one side.
        _ => {
            let w = rng.random_range(0.0..3.0);
            if rng.random() {
                Interval::new(0.0, w)
            } else {
                Interval::new(-w, 0.0)
            }
        }
    }
}

/// A box within about `10^-k` of `jπ/2`, some of them `jπ/2` itself (as
/// rounded) or a few ulps wide.
fn near_half_pi_multiple(rng: &mut ChaCha8Rng) -> Interval {
    let j: i32 = rng.random_range(-1000..1001);
    let offset = rng.random_range(-1.0..1.0) * 10f64.powi(-rng.random_range(0..17));
    let lo = f64::from(j) * FRAC_PI_2 + offset;
    let hi = match rng.random_range(0..3) {
        0 => lo,
        1 => lo.next_up().next_up().next_up(),
        _ => lo + 10f64.powi(-rng.random_range(0..13)),
    };
    Interval::new(lo, hi)
}

/// A point of `b`: an endpoint half the time, else uniform inside.
fn random_point(rng: &mut ChaCha8Rng, b: Interval) -> f64 {
    match rng.random_range(0..4) {
        0 => b.lo(),
        1 => b.hi(),
        _ => (b.lo() + rng.random::<f64>() * (b.hi() - b.lo())).clamp(b.lo(), b.hi()),
    }
}

/// Whether `r` contains the `f64` result `v` (an overflow to `±∞` must meet
/// an unbounded side).
fn encloses(r: Interval, v: f64) -> bool {
    if v == f64::INFINITY {
        r.hi() == f64::INFINITY
    } else if v == f64::NEG_INFINITY {
        r.lo() == f64::NEG_INFINITY
    } else {
        r.contains(v)
    }
}

/// Checks `interval(boxes)` against `point(points)` over `BOXES / split`
/// random boxes; `point` returns NaN outside the operation's domain.
fn check<const N: usize>(
    name: &str,
    seed: u64,
    split: usize,
    boxes: fn(&mut ChaCha8Rng) -> Interval,
    interval: impl Fn([Interval; N]) -> Interval,
    point: impl Fn([f64; N]) -> f64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut checked, mut outside) = (0, 0);
    for _ in 0..BOXES / split {
        let xs: [Interval; N] = core::array::from_fn(|_| boxes(&mut rng));
        let r = interval(xs);
        for _ in 0..POINTS {
            let ps = xs.map(|x| random_point(&mut rng, x));
            let v = point(ps);
            if v.is_nan() {
                outside += 1;
                continue;
            }
            assert!(
                encloses(r, v),
                "{name}{xs:?} = {r:?} misses {v:e} at {ps:?}"
            );
            checked += 1;
        }
    }
    eprintln!("{name}: {checked} points checked, {outside} outside the domain");
}

/// A divisor, or NaN for zero (outside the domain).
fn nonzero(y: f64) -> f64 {
    if y == 0.0 { f64::NAN } else { y }
}

#[test]
fn add() {
    check("add", 1, 1, random_box, |[x, y]| x + y, |[x, y]| x + y);
}

#[test]
fn sub() {
    check("sub", 2, 1, random_box, |[x, y]| x - y, |[x, y]| x - y);
}

#[test]
fn mul() {
    check("mul", 3, 1, random_box, |[x, y]| x * y, |[x, y]| x * y);
}

#[test]
fn div() {
    check(
        "div",
        4,
        1,
        random_box,
        |[x, y]| x / y,
        |[x, y]| x / nonzero(y),
    );
}

#[test]
fn neg() {
    check("neg", 5, 1, random_box, |[x]| -x, |[x]| -x);
}

#[test]
fn recip() {
    check(
        "recip",
        6,
        1,
        random_box,
        |[x]| x.recip(),
        |[x]| 1.0 / nonzero(x),
    );
}

#[test]
fn sqr() {
    check("sqr", 7, 1, random_box, |[x]| x.sqr(), |[x]| Scalar::sqr(x));
}

#[test]
fn powi() {
    for n in -6..=6 {
        check(
            &format!("powi({n})"),
            (100 + n) as u64,
            10,
            random_box,
            |[x]| x.powi(n),
            |[x]| {
                if n < 0 {
                    Scalar::powi(nonzero(x), n)
                } else {
                    Scalar::powi(x, n)
                }
            },
        );
    }
}

#[test]
fn sqrt() {
    check(
        "sqrt",
        9,
        1,
        random_box,
        |[x]| x.sqrt(),
        |[x]| Scalar::sqrt(x),
    );
}

#[test]
fn abs() {
    check(
        "abs",
        10,
        1,
        random_box,
        |[x]| x.abs(),
        |[x]| Scalar::abs(x),
    );
}

#[test]
fn sin() {
    check(
        "sin",
        11,
        2,
        random_box,
        |[x]| x.sin(),
        |[x]| Scalar::sin(x),
    );
    check(
        "sin near jπ/2",
        12,
        2,
        near_half_pi_multiple,
        |[x]| x.sin(),
        |[x]| Scalar::sin(x),
    );
}

#[test]
fn cos() {
    check(
        "cos",
        13,
        2,
        random_box,
        |[x]| x.cos(),
        |[x]| Scalar::cos(x),
    );
    check(
        "cos near jπ/2",
        14,
        2,
        near_half_pi_multiple,
        |[x]| x.cos(),
        |[x]| Scalar::cos(x),
    );
}

/// `sin x · cos y + x² / (1 + y²) − (x y)³`.
fn g<S: Scalar>(x: S, y: S) -> S {
    x.sin() * y.cos() + x.sqr() / (S::from_f64(1.0) + y.sqr()) - (x * y).powi(3)
}

/// `√|x| · y⁻² − cos(x − y) / (2 + sin y)`.
fn h<S: Scalar>(x: S, y: S) -> S {
    x.abs().sqrt() * y.powi(-2) - (x - y).cos() / (S::from_f64(2.0) + y.sin())
}

#[test]
fn composite() {
    check("g", 15, 1, random_box, |[x, y]| g(x, y), |[x, y]| g(x, y));
    check(
        "h",
        16,
        1,
        random_box,
        |[x, y]| h(x, y),
        |[x, y]| h(x, nonzero(y)),
    );
}
