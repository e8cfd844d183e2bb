//! The ITF1788 elementary-operation vectors (`tests/itf1788/`), minimal
//! (bare-interval) test cases of every operation `Interval` implements.
//!
//! Each case `op args = [c, d];` gives the tightest IEEE 1788 result. We check
//! that our result contains it, is empty exactly when it is, and exceeds it by
//! at most a per-operation number of ulps on each side.

use vitrum_scalar::{Interval, Scalar};

const SUITE: &str = include_str!("itf1788/libieeep1788_tests_elem.itl");

/// The largest number of ulps we report exactly; anything wider is as bad.
const ULP_CAP: u32 = 1000;

/// An argument of a test case.
#[derive(Clone, Copy, Debug)]
enum Arg {
    Interval(Interval),
    Int(i32),
}

/// Parses a bound: `infinity`, a decimal (Rust's parser rounds to nearest,
/// which is how the suite's decimal inputs are meant), or a hex float.
fn parse_number(s: &str) -> f64 {
    let lower = s.trim().to_ascii_lowercase();
    let (negative, body) = match lower.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, lower.strip_prefix('+').unwrap_or(&lower)),
    };
    let magnitude = if body == "infinity" {
        f64::INFINITY
    } else if let Some(hex) = body.strip_prefix("0x") {
        parse_hex(hex)
    } else {
        body.parse()
            .unwrap_or_else(|e| panic!("bad number {s:?}: {e}"))
    };
    if negative { -magnitude } else { magnitude }
}

/// Parses the digits of a hex float `h.hhhp±e` (after `0x`) exactly.
///
/// The standard library has no hex-float parser, so we build the value by
/// hand: the hex digits form an integer significand `m` and the value is
/// `m · 2^(e − 4·#fraction digits)`. With `m < 2^53` it converts to `f64`
/// exactly, and scaling by 2 or 1/2 one step at a time is exact too, because
/// every intermediate `m · 2^j` lies between `m` and the final value, which
/// the suite only ever gives representable.
fn parse_hex(s: &str) -> f64 {
    let (digits, exponent) = s.split_once('p').expect("hex float without exponent");
    let mut exponent: i32 = exponent.parse().expect("bad binary exponent");
    let (int_part, frac_part) = digits.split_once('.').unwrap_or((digits, ""));
    let mut m: u64 = 0;
    for c in int_part.chars().chain(frac_part.chars()) {
        m = m << 4 | u64::from(c.to_digit(16).expect("bad hex digit"));
    }
    exponent -= 4 * frac_part.len() as i32;
    while m != 0 && m.is_multiple_of(2) {
        m /= 2;
        exponent += 1;
    }
    assert!(m < 1 << 53, "hex significand {s:?} is not exact in f64");
    let mut x = m as f64;
    while exponent > 0 {
        x *= 2.0;
        exponent -= 1;
    }
    while exponent < 0 {
        x *= 0.5;
        exponent += 1;
    }
    x
}

/// Parses `[empty]`, `[entire]` or `[a, b]` (without the brackets).
fn parse_interval(s: &str) -> Interval {
    match s.trim() {
        "empty" => Interval::EMPTY,
        "entire" => Interval::ENTIRE,
        bounds => {
            let (a, b) = bounds.split_once(',').expect("interval without comma");
            Interval::new(parse_number(a), parse_number(b))
        }
    }
}

/// Splits `[…] [ … ] 3` into interval and integer arguments.
fn parse_args(s: &str) -> Vec<Arg> {
    let mut args = Vec::new();
    let mut rest = s.trim();
    while !rest.is_empty() {
        if let Some(inner) = rest.strip_prefix('[') {
            let end = inner.find(']').expect("unclosed interval");
            args.push(Arg::Interval(parse_interval(&inner[..end])));
            rest = inner[end + 1..].trim_start();
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            args.push(Arg::Int(rest[..end].parse().expect("bad integer argument")));
            rest = rest[end..].trim_start();
        }
    }
    args
}

/// The lines `op args = result;` of `testcase <name> { … }`.
fn cases(name: &str) -> Vec<(String, Vec<Arg>, Interval)> {
    let header = format!("testcase {name} {{");
    let body = SUITE
        .lines()
        .skip_while(|l| l.trim() != header)
        .skip(1)
        .take_while(|l| l.trim() != "}");
    let mut cases = Vec::new();
    for line in body {
        let line = line.trim();
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        let line = line.strip_suffix(';').expect("case without ';'");
        let (lhs, rhs) = line.split_once('=').expect("case without '='");
        let (op, args) = lhs.trim().split_once(' ').expect("case without arguments");
        let expected = parse_args(rhs);
        let [Arg::Interval(expected)] = expected[..] else {
            panic!("unexpected result {rhs:?}");
        };
        cases.push((op.to_string(), parse_args(args), expected));
    }
    assert!(!cases.is_empty(), "no cases in {name}");
    cases
}

/// Evaluates one case, or `None` for an operation we do not implement.
fn eval(op: &str, args: &[Arg]) -> Option<Interval> {
    use Arg::{Int, Interval as I};
    Some(match (op, args) {
        ("pos", [I(x)]) => *x,
        ("neg", [I(x)]) => -*x,
        ("add", [I(x), I(y)]) => *x + *y,
        ("sub", [I(x), I(y)]) => *x - *y,
        ("mul", [I(x), I(y)]) => *x * *y,
        ("div", [I(x), I(y)]) => *x / *y,
        ("recip", [I(x)]) => x.recip(),
        ("sqr", [I(x)]) => x.sqr(),
        ("sqrt", [I(x)]) => x.sqrt(),
        ("pown", [I(x), Int(n)]) => x.powi(*n),
        ("sin", [I(x)]) => x.sin(),
        ("cos", [I(x)]) => x.cos(),
        ("abs", [I(x)]) => x.abs(),
        _ => return None,
    })
}

/// Next-up steps from `a` to `b >= a`, capped at `ULP_CAP`.
fn ulps(mut a: f64, b: f64) -> u32 {
    let mut n = 0;
    while a < b && n < ULP_CAP {
        a = a.next_up();
        n += 1;
    }
    n
}

/// Runs `testcase minimal_<op>_test`, allowing `tolerance` ulps of excess
/// width per side; returns the largest excess seen.
fn run(op: &str, tolerance: u32) -> u32 {
    let mut worst = 0;
    let mut failures = Vec::new();
    let mut ran = 0;
    let mut skipped = 0;
    for (name, args, expected) in cases(&format!("minimal_{op}_test")) {
        let Some(got) = eval(&name, &args) else {
            skipped += 1;
            continue;
        };
        ran += 1;
        let ok = if expected.is_empty() {
            got.is_empty()
        } else if got.is_empty() || !got.contains_interval(&expected) {
            false
        } else {
            let excess = ulps(got.lo(), expected.lo()).max(ulps(expected.hi(), got.hi()));
            worst = worst.max(excess);
            excess <= tolerance
        };
        if !ok {
            failures.push(format!("{name} {args:?} = {got:?}, expected {expected:?}"));
        }
    }
    eprintln!("{op}: {ran} cases, {skipped} skipped, widest excess {worst} ulp(s)");
    assert_eq!(skipped, 0, "{op}: skipped cases");
    assert!(failures.is_empty(), "{op}:\n{}", failures.join("\n"));
    worst
}

#[test]
fn hex_parser() {
    assert_eq!(parse_number("0X1.921FB54442D18P+1"), core::f64::consts::PI);
    assert_eq!(parse_number("-0x1.FFFFFFFFFFFFFp1023"), -f64::MAX);
    assert_eq!(parse_number("0X0.0000000000001P-1022"), f64::from_bits(1));
    assert_eq!(parse_number("0X0.4P-1022"), f64::MIN_POSITIVE / 4.0);
    assert_eq!(parse_number("0X1.388P+13"), 10000.0);
    assert_eq!(parse_number("0X0P+0"), 0.0);
    assert_eq!(parse_number("-infinity"), f64::NEG_INFINITY);
}

#[test]
fn pos() {
    run("pos", 0);
}

#[test]
fn neg() {
    run("neg", 0);
}

#[test]
fn add() {
    run("add", 0);
}

#[test]
fn sub() {
    run("sub", 0);
}

#[test]
fn mul() {
    run("mul", 0);
}

#[test]
fn div() {
    run("div", 0);
}

#[test]
fn recip() {
    run("recip", 0);
}

#[test]
fn sqr() {
    run("sqr", 0);
}

#[test]
fn sqrt() {
    run("sqrt", 0);
}

#[test]
fn abs() {
    run("abs", 0);
}

/// Each of the chained products of square-and-multiply rounds outwards, and
/// squaring doubles the excess so far: `13.1⁸` comes out 6 ulps wide.
#[test]
fn pown() {
    run("pown", 6);
}

/// `libm`'s value, widened by two ulps each side.
#[test]
fn sin() {
    run("sin", 2);
}

#[test]
fn cos() {
    run("cos", 2);
}
