//! Frames must be rotations: `SᵀS = I` and `det S = +1`.
//!
//! A frame is a function of θ and the parameters, so the check is numerical:
//! its tape is evaluated at a few pseudo-random states θᵢ ∈ [−π, π] (the same
//! ones for every spec) with the parameters at their defaults. The usual
//! mistakes (a sum where a product was meant, a scale, a mirror) break the
//! identities at almost every state, so a few samples catch them. Rotation
//! entries are at most 1 in size, so the tolerance on the entries of
//! `SᵀS − I` is relative to those of I and only absorbs rounding.

use super::Lowerer;
use super::matrix3::{Matrix3, determinant, from_row_major};
use crate::symbols::{Sym, vars};
use crate::tape::Tape;
use crate::value::Matrix;
use std::f64::consts::PI;
use syn::Expr;
use syn::spanned::Spanned;

/// How many states each frame is checked at.
const SAMPLES: usize = 4;
/// The largest |(SᵀS − I)ᵢⱼ| taken for rounding.
const TOLERANCE: f64 = 1e-9;

impl Lowerer {
    /// The frame `e` of `owner` (e.g. "body `link2`"): a 3×3 matrix of the
    /// coordinates and parameters that is a rotation. A frame that breaks
    /// these rules is reported and still returned, so that later uses of its
    /// body do not cascade into more errors.
    pub(super) fn frame(&mut self, e: &Expr, owner: &str) -> Option<Matrix> {
        let m = self.matrix(e, 3)?;
        let what = format!("the frame of {owner}");
        if self.require_geometric(&m.data, e.span(), &what)
            && let Some(defect) = self.rotation_defect(&m)
        {
            self.diags
                .error(e.span(), format!("{what} is not a rotation: {defect}"));
        }
        Some(m)
    }

    /// Why `frame` (of the coordinates and parameters only) is not a rotation
    /// at one of the sampled states, if it is not.
    fn rotation_defect(&self, frame: &Matrix) -> Option<String> {
        let (name, n) = self
            .coordinates
            .as_ref()
            .map_or(("θ", 0), |c| (c.name.as_str(), c.len));
        let mut inputs = vars(Sym::Coord, n);
        inputs.extend(vars(Sym::Param, self.params.len()));
        let tape = Tape::new(&self.g, &frame.data, &inputs);
        let mut seed = 0;
        for _ in 0..SAMPLES {
            let theta: Vec<f64> = (0..n)
                .map(|_| PI * (2.0 * unit_random(&mut seed) - 1.0))
                .collect();
            let mut x = theta.clone();
            x.extend(self.params.iter().map(|p| p.default));
            let s = from_row_major(&tape.eval_f64(&x));
            let at = format!("at {name} = {}", format_state(&theta));
            let deviation = orthonormality_deviation(&s);
            if deviation > TOLERANCE || deviation.is_nan() {
                return Some(format!(
                    "{at}, the largest entry of |SᵀS − I| is {}",
                    format_deviation(deviation)
                ));
            }
            if determinant(&s) < 0.0 {
                return Some(format!("{at}, det S = -1 (a reflection)"));
            }
        }
        None
    }
}

/// `max |(SᵀS − I)ᵢⱼ|`, NaN if an entry is NaN.
fn orthonormality_deviation(s: &Matrix3) -> f64 {
    let entry = |i: usize, j: usize| {
        let gram: f64 = (0..3).map(|k| s[k][i] * s[k][j]).sum();
        let identity = if i == j { 1.0 } else { 0.0 };
        (gram - identity).abs()
    };
    (0..3)
        .flat_map(|i| (0..3).map(move |j| entry(i, j)))
        .fold(
            0.0,
            |worst, d| if d > worst || d.is_nan() { d } else { worst },
        )
}

/// A deviation to three decimals, or to two digits below 0.001 (`0.300`,
/// `2.5e-7`).
fn format_deviation(d: f64) -> String {
    if d >= 1e-3 {
        format!("{d:.3}")
    } else {
        format!("{d:.1e}")
    }
}

/// A number in [0, 1) from a SplitMix64 stream.
fn unit_random(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// `[0.123, -2.5]`.
fn format_state(theta: &[f64]) -> String {
    let entries: Vec<String> = theta.iter().map(|t| format!("{t:.3}")).collect();
    format!("[{}]", entries.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthonormality_deviation_is_the_largest_entry_of_the_gram_defect() {
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(orthonormality_deviation(&identity), 0.0);
        let (c, s) = (0.6, 0.8);
        let turn = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        assert!(orthonormality_deviation(&turn) < 1e-15);
        let stretched = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(orthonormality_deviation(&stretched), 3.0);
        let mut undefined = identity;
        undefined[2][1] = f64::NAN;
        assert!(orthonormality_deviation(&undefined).is_nan());
    }

    #[test]
    fn samples_lie_in_the_unit_interval_and_differ() {
        let mut seed = 0;
        let u: Vec<f64> = (0..64).map(|_| unit_random(&mut seed)).collect();
        assert!(u.iter().all(|x| (0.0..1.0).contains(x)));
        assert!(u.windows(2).all(|w| w[0] != w[1]));
    }
}
