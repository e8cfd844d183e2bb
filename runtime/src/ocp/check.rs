//! The checks of an OCP's data, one function per check, shared by
//! [`OcpSpec::validate`](super::OcpSpec::validate) and the scenario files
//! (which place each problem in their text): each reports what is wrong
//! with the field it is given, under that field's name.

use super::problem::Bound;
use crate::Model;
use std::fmt;

/// What is wrong with one field of an OCP.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// A list of the wrong length; `what` says what it lists (plural).
    #[error("needs {expected} {}, got {got}", Counted(*expected, what))]
    Length {
        /// Entries needed.
        expected: usize,
        /// Entries given.
        got: usize,
        /// What they are, e.g. `entries (one per coordinate)`.
        what: &'static str,
    },
    /// NaN or ±∞ where a number is needed.
    #[error("must be a finite number, got {0}")]
    NotFinite(f64),
    /// A bound `[lo, hi]` with a NaN end.
    #[error("a bound must not be NaN: [{0}, {1}]")]
    NanBound(f64, f64),
    /// A bound `[lo, hi]` with `lo > hi`.
    #[error("empty bound: lo = {0} > hi = {1}")]
    Reversed(f64, f64),
    /// `[∞, ∞]` or `[−∞, −∞]`: no number lies in it.
    #[error("empty bound: [{0}, {1}]")]
    Unreachable(f64, f64),
    /// Final-time bounds that are not `0 < lo ≤ hi < ∞`.
    #[error("the final time needs 0 < lo ≤ hi < inf, got [{0}, {1}]")]
    TimeBounds(f64, f64),
    /// A count of zero where at least one is needed (`what`: of what).
    #[error("needs at least 1 {0}, got 0")]
    Zero(&'static str),
    /// A value outside its bound (`origin`: how a computed value came
    /// about, e.g. `gravity-holding`; such a value is shown to 6 digits).
    #[error("{} is outside {bound} = [{lo}, {hi}]", Shown(*value, *origin))]
    Outside {
        /// The value.
        value: f64,
        /// Where a value not given as such came from.
        origin: Option<&'static str>,
        /// The bound's field.
        bound: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A fixed boundary state violates the pieces `c(s, 0) ≤ 0` of one
    /// constraint.
    #[error("the {state} state violates {}", Violations(pieces, measure))]
    Violates {
        /// `initial` or `target`.
        state: String,
        /// Each violated piece and its value `c(s, 0) > 0`.
        pieces: Vec<(String, f64)>,
        /// The constraint's quantity and its bound, if the model names it.
        measure: Option<(String, f64, f64)>,
    },
    /// A field that has no default was not given.
    #[error("must be given")]
    Missing,
    /// A value outside the range a setting allows (`needs`, e.g.
    /// `0 < ε < inf`).
    #[error("needs {needs}, got {got}")]
    Needs {
        /// The allowed range.
        needs: &'static str,
        /// The value given.
        got: String,
    },
    /// A weight that is not positive and finite.
    #[error("must be positive and finite, got {0}")]
    NotPositive(f64),
    /// A square matrix whose entries (i, j) and (j, i) differ.
    #[error("is not symmetric: entry ({i}, {j}) = {a}, ({j}, {i}) = {b}")]
    NotSymmetric {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// Entry (i, j).
        a: f64,
        /// Entry (j, i).
        b: f64,
    },
    /// A symmetric matrix that is not positive definite.
    #[error("is not positive definite: its smallest eigenvalue is {0:e}")]
    NotPositiveDefinite(f64),
}

/// A problem with one field of an OCP: its name (`theta[1]`,
/// `initial.u[2]`, a scenario's `bounds.theta[1]`) and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct SpecError {
    /// The field.
    pub field: String,
    /// What is wrong with it.
    pub problem: Problem,
}

impl SpecError {
    /// The first of `found`, if any.
    pub(crate) fn first(found: Vec<SpecError>) -> Result<(), SpecError> {
        found.into_iter().next().map_or(Ok(()), Err)
    }
}

/// Where the checks report what they find.
pub(crate) trait Report {
    /// `field` has `problem`.
    fn report(&mut self, field: String, problem: Problem);
}

impl Report for Vec<SpecError> {
    fn report(&mut self, field: String, problem: Problem) {
        self.push(SpecError { field, problem });
    }
}

/// The parts of a state s = (θ, θ̇, u), by field name.
pub(crate) const STATE_PARTS: [&str; 3] = ["theta", "theta_dot", "u"];

/// What a per-coordinate list of entries holds.
pub(crate) const PER_COORDINATE: &str = "entries (one per coordinate)";

/// `got == expected`, else a [`Problem::Length`].
pub(crate) fn length(
    r: &mut impl Report,
    field: &str,
    got: usize,
    expected: usize,
    what: &'static str,
) -> bool {
    if got != expected {
        r.report(
            field.into(),
            Problem::Length {
                expected,
                got,
                what,
            },
        );
    }
    got == expected
}

/// `x` is a finite number.
pub(crate) fn finite(r: &mut impl Report, field: String, x: f64) {
    if !x.is_finite() {
        r.report(field, Problem::NotFinite(x));
    }
}

/// `n` entries (`what`), each finite or `None` (free).
pub(crate) fn entries(
    r: &mut impl Report,
    field: &str,
    x: &[Option<f64>],
    n: usize,
    what: &'static str,
) {
    if length(r, field, x.len(), n, what) {
        for (i, x) in x.iter().enumerate() {
            if let Some(x) = *x {
                finite(r, format!("{field}[{i}]"), x);
            }
        }
    }
}

/// `n` rows of `width` finite numbers (`what`: of the rows, of the entries).
pub(crate) fn rows(
    r: &mut impl Report,
    field: &str,
    rows: &[Vec<f64>],
    (n, width): (usize, usize),
    what: (&'static str, &'static str),
) {
    if length(r, field, rows.len(), n, what.0) {
        for (k, x) in rows.iter().enumerate() {
            row(r, &format!("{field}[{k}]"), x, width, what.1);
        }
    }
}

/// `width` finite numbers (`what`: of the entries).
pub(crate) fn row(r: &mut impl Report, field: &str, x: &[f64], width: usize, what: &'static str) {
    if length(r, field, x.len(), width, what) {
        for (i, &x) in x.iter().enumerate() {
            finite(r, format!("{field}[{i}]"), x);
        }
    }
}

/// A symmetric positive definite `n × n` matrix, row-major: its size,
/// finite entries, symmetry (to 1e-12 relative) and smallest eigenvalue.
pub(crate) fn spd(r: &mut impl Report, field: &str, m: &[f64], n: usize) {
    if !length(r, field, m.len(), n * n, "entries (n × n, row-major)") {
        return;
    }
    if let Some(k) = m.iter().position(|v| !v.is_finite()) {
        r.report(field.into(), Problem::NotFinite(m[k]));
        return;
    }
    for i in 0..n {
        for j in 0..i {
            let (a, b) = (m[i * n + j], m[j * n + i]);
            if (a - b).abs() > 1e-12 * a.abs().max(b.abs()).max(1e-300) {
                r.report(field.into(), Problem::NotSymmetric { i, j, a, b });
                return;
            }
        }
    }
    let smallest = nalgebra::DMatrix::from_row_slice(n, n, m)
        .symmetric_eigenvalues()
        .min();
    if smallest <= 0.0 {
        r.report(field.into(), Problem::NotPositiveDefinite(smallest));
    }
}

/// `n` positive, finite weights.
pub(crate) fn positive(r: &mut impl Report, field: &str, w: &[f64], n: usize) {
    if length(r, field, w.len(), n, "weights")
        && let Some(i) = w.iter().position(|v| !(*v > 0.0 && v.is_finite()))
    {
        r.report(format!("{field}[{i}]"), Problem::NotPositive(w[i]));
    }
}

/// `value` satisfies `holds`, which `needs` states (e.g. `0 < ε < inf`).
pub(crate) fn needs(
    r: &mut impl Report,
    field: &str,
    value: f64,
    holds: impl Fn(f64) -> bool,
    needs: &'static str,
) {
    if !holds(value) {
        let got = value.to_string();
        r.report(field.into(), Problem::Needs { needs, got });
    }
}

/// Bounds `0 < lo ≤ hi < ∞` of a positive rate.
pub(crate) fn rate_bounds(r: &mut impl Report, field: &str, (lo, hi): Bound) {
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        let got = format!("[{lo}, {hi}]");
        let needs = "0 < lo ≤ hi < inf";
        r.report(field.into(), Problem::Needs { needs, got });
    }
}

/// `n` non-empty bounds `[lo, hi]`, one per coordinate (±∞ allowed).
pub(crate) fn bounds(r: &mut impl Report, field: &str, bounds: &[Bound], n: usize) {
    if length(r, field, bounds.len(), n, "bounds (one per coordinate)") {
        for (i, &(lo, hi)) in bounds.iter().enumerate() {
            let problem = if lo.is_nan() || hi.is_nan() {
                Problem::NanBound(lo, hi)
            } else if lo > hi {
                Problem::Reversed(lo, hi)
            } else if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                Problem::Unreachable(lo, hi)
            } else {
                continue;
            };
            r.report(format!("{field}[{i}]"), problem);
        }
    }
}

/// Bounds of the final time: `0 < lo ≤ hi < ∞`.
pub(crate) fn time_bounds(r: &mut impl Report, field: &str, (lo, hi): Bound) {
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        r.report(field.into(), Problem::TimeBounds(lo, hi));
    }
}

/// A count of at least one `what`.
pub(crate) fn at_least_one(r: &mut impl Report, field: &str, count: usize, what: &'static str) {
    if count < 1 {
        r.report(field.into(), Problem::Zero(what));
    }
}

/// `lo ≤ x ≤ hi` (false for NaN), `[lo, hi]` being the field `bound`.
pub(crate) fn within(
    r: &mut impl Report,
    field: String,
    (value, origin): (f64, Option<&'static str>),
    bound: &str,
    (lo, hi): Bound,
) {
    if !(lo <= value && value <= hi) {
        let bound = bound.to_owned();
        let problem = Problem::Outside {
            value,
            origin,
            bound,
            lo,
            hi,
        };
        r.report(field, problem);
    }
}

/// The fixed entries of the boundary state `name`, s = (θ, θ̇, u) with
/// parts as long as their bounds, within the bounds of their parts (named
/// `{prefix}theta[i]`, …); `origin(part)` says where a part's values came
/// from when they were not given.
pub(crate) fn state_within(
    r: &mut impl Report,
    name: &str,
    s: &[Option<f64>],
    bounds: [&[Bound]; 3],
    prefix: &str,
    origin: impl Fn(usize) -> Option<&'static str>,
) {
    let mut first = 0;
    for (block, (part, bounds)) in STATE_PARTS.into_iter().zip(bounds).enumerate() {
        let entries = &s[first..first + bounds.len()];
        first += bounds.len();
        for (i, (&bound, &x)) in bounds.iter().zip(entries).enumerate() {
            if let Some(x) = x {
                let field = format!("{name}.{part}[{i}]");
                within(
                    r,
                    field,
                    (x, origin(block)),
                    &format!("{prefix}{part}[{i}]"),
                    bound,
                );
            }
        }
    }
}

/// `c(s, 0) ≤ 0` for every smooth constraint piece at the boundary state
/// `name`; one problem per violated constraint, naming its pieces.
pub(crate) fn constraints_hold<M: Model>(r: &mut impl Report, model: &M, name: &str, s: &[f64]) {
    let w = vec![0.0; model.nw()];
    let mut c = vec![0.0; model.piece_names().len()];
    model.constraints(s, &w, &mut c);
    let (mut measure, mut bound) = (
        vec![0.0; model.measure_names().len()],
        vec![0.0; model.measure_names().len()],
    );
    model.measures(s, &w, &mut measure);
    model.measure_bounds(s, &w, &mut bound);
    // A constraint's pieces are adjacent: report each violated one once.
    let pieces: Vec<usize> = (0..c.len()).collect();
    let constraint = |k: usize| model.piece_measures()[k];
    for group in pieces.chunk_by(|&a, &b| constraint(a) == constraint(b)) {
        let violated: Vec<(String, f64)> = (group.iter())
            .filter(|&&k| c[k] > 0.0 || c[k].is_nan())
            .map(|&k| (model.piece_names()[k].to_string(), c[k]))
            .collect();
        if violated.is_empty() {
            continue;
        }
        let k = constraint(group[0]);
        let measure = Some((model.measure_names()[k].to_string(), measure[k], bound[k]));
        let problem = Problem::Violates {
            state: name.to_owned(),
            pieces: violated,
            measure,
        };
        r.report(name.into(), problem);
    }
}

/// `what` (a plural, e.g. `entries (one per control)`) for a count: its
/// first word in the singular when the count is 1.
struct Counted<'a>(usize, &'a str);

impl fmt::Display for Counted<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Counted(count, what) = *self;
        let (word, rest) = what.split_at(what.find(' ').unwrap_or(what.len()));
        match (count, word.strip_suffix("ies"), word.strip_suffix('s')) {
            (1, Some(stem), _) => write!(f, "{stem}y{rest}"),
            (1, None, Some(stem)) => write!(f, "{stem}{rest}"),
            _ => f.write_str(what),
        }
    }
}

/// A value as [`Problem::Outside`] shows it: as given, or to 6 digits
/// with its origin.
struct Shown(f64, Option<&'static str>);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(origin) => write!(f, "{} ({origin})", num(self.0)),
            None => write!(f, "{}", self.0),
        }
    }
}

/// The pieces of [`Problem::Violates`]: `` `sigma_x[+-]` = 30638.4 > 0 and … (sigma_x = 31638.4 > 1000)``.
struct Violations<'a>(&'a [(String, f64)], &'a Option<(String, f64, f64)>);

impl fmt::Display for Violations<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, (piece, c)) in self.0.iter().enumerate() {
            let and = if k > 0 { " and " } else { "" };
            write!(f, "{and}`{piece}` = {} > 0", num(*c))?;
        }
        if let Some((name, value, bound)) = self.1 {
            write!(f, " ({name} = {} > {})", num(*value), num(*bound))?;
        }
        Ok(())
    }
}

/// A computed number, to 6 significant digits.
fn num(x: f64) -> String {
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if rounded == 0.0 || !rounded.is_finite() || (1e-4..1e9).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_infinite_bounds_are_problems_not_panics() {
        let mut found = Vec::new();
        let inf = f64::INFINITY;
        bounds(&mut found, "theta", &[(-inf, inf), (f64::NAN, 3.0)], 2);
        bounds(&mut found, "v", &[(inf, inf), (-20.0, 20.0)], 2);
        time_bounds(&mut found, "time", (f64::NAN, f64::NAN));
        let found: Vec<String> = found.iter().map(ToString::to_string).collect();
        assert_eq!(
            found,
            [
                "theta[1]: a bound must not be NaN: [NaN, 3]",
                "v[0]: empty bound: [inf, inf]",
                "time: the final time needs 0 < lo ≤ hi < inf, got [NaN, NaN]",
            ]
        );
    }

    #[test]
    fn computed_values_are_shown_short_and_given_ones_exactly() {
        let mut found = Vec::new();
        within(
            &mut found,
            "u".into(),
            (4.699014525, Some("gravity-holding")),
            "bounds.u",
            (-4.0, 4.0),
        );
        within(
            &mut found,
            "t".into(),
            (20.000001, None),
            "time",
            (0.1, 10.0),
        );
        within(
            &mut found,
            "t".into(),
            (f64::NAN, None),
            "time",
            (0.1, 10.0),
        );
        let found: Vec<String> = found.iter().map(|e| e.problem.to_string()).collect();
        assert_eq!(
            found,
            [
                "4.69901 (gravity-holding) is outside bounds.u = [-4, 4]",
                "20.000001 is outside time = [0.1, 10]",
                "NaN is outside time = [0.1, 10]",
            ]
        );
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(31638.123456), "31638.1");
        assert_eq!(num(-4.699014525), "-4.69901");
        assert_eq!(num(1.5e-12), "1.5e-12");
        assert_eq!(num(0.0), "0");
    }
}
