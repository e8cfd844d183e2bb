//! The functions a bounder encloses: smooth maps `g : Rⁿ → Rᵐ` whose
//! components are bounded one by one, and the two a [`Model`] provides.

use crate::Model;
use vitrum_scalar::Scalar;

/// A smooth map `g : Rⁿ → Rᵐ` with its first and second derivatives, all
/// generic over [`Scalar`] so that they evaluate on `f64` (the optimised
/// bounder) and on [`Interval`](crate::Interval) (the certified one).
///
/// The bounders only ever need these three functions, so hand-written maps
/// (tests) and model adapters ([`Dynamics`], [`ConstraintPieces`]) are
/// treated alike. Every output is written into a caller-provided slice.
pub trait SmoothMap: Sync {
    /// Input dimension n.
    fn dim(&self) -> usize;
    /// Number of components m.
    fn rows(&self) -> usize;
    /// `g(z)` (m).
    fn value<S: Scalar>(&self, z: &[S], out: &mut [S]);
    /// The Jacobian `∂g/∂z` (m × n, row-major: row i is `∇gᵢ(z)ᵀ`).
    fn jacobian<S: Scalar>(&self, z: &[S], out: &mut [S]);
    /// `∇²gᵢ(z)` for every component (m blocks of n × n, row-major).
    fn hessians<S: Scalar>(&self, z: &[S], out: &mut [S]);
    /// An earlier component whose negation component i is, up to a
    /// constant, if any: their remainders are each other's negation, so
    /// one search bounds both.
    fn negation(&self, i: usize) -> Option<usize> {
        let _ = i;
        None
    }
}

/// The rows [`Model::hessian_rows`] of the dynamics `f(s, w)` as a function of
/// `z = (s, w)`: the only rows with a nonzero remainder (the others are
/// affine in z).
pub struct Dynamics<'m, M>(pub &'m M);

impl<M: Model> SmoothMap for Dynamics<'_, M> {
    fn dim(&self) -> usize {
        self.0.ns() + self.0.nw()
    }

    fn rows(&self) -> usize {
        self.0.hessian_rows().len()
    }

    fn value<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let mut f = vec![S::from_f64(0.0); self.0.ns()];
        self.0
            .dynamics(&z[..self.0.ns()], &z[self.0.ns()..], &mut f);
        for (o, &i) in out.iter_mut().zip(self.0.hessian_rows()) {
            *o = f[i];
        }
    }

    fn jacobian<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let (ns, nw) = (self.0.ns(), self.0.nw());
        let (s, w) = z.split_at(ns);
        let mut js = vec![S::from_f64(0.0); ns * ns];
        let mut jw = vec![S::from_f64(0.0); ns * nw];
        self.0.jac_s(s, w, &mut js);
        self.0.jac_w(s, w, &mut jw);
        for (row, &i) in out.chunks_exact_mut(ns + nw).zip(self.0.hessian_rows()) {
            row[..ns].copy_from_slice(&js[i * ns..][..ns]);
            row[ns..].copy_from_slice(&jw[i * nw..][..nw]);
        }
    }

    fn hessians<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        self.0.hessians(&z[..self.0.ns()], &z[self.0.ns()..], out);
    }
}

/// The smooth constraint pieces `c(s)` ([`Model::piece_names`]) as functions of
/// the state alone, at `w = 0`: the tightening `c(q) + √(∇cᵀQ∇c) + Ω_c`
/// ranges over the tube E(q, Q) only.
pub struct ConstraintPieces<'m, M>(pub &'m M);

impl<M: Model> ConstraintPieces<'_, M> {
    /// `w = 0`.
    fn no_disturbance<S: Scalar>(&self) -> Vec<S> {
        vec![S::from_f64(0.0); self.0.nw()]
    }
}

impl<M: Model> SmoothMap for ConstraintPieces<'_, M> {
    fn dim(&self) -> usize {
        self.0.ns()
    }

    fn rows(&self) -> usize {
        self.0.piece_names().len()
    }

    fn value<S: Scalar>(&self, s: &[S], out: &mut [S]) {
        self.0.constraints(s, &self.no_disturbance(), out);
    }

    fn jacobian<S: Scalar>(&self, s: &[S], out: &mut [S]) {
        self.0.constraint_jac(s, &self.no_disturbance(), out);
    }

    fn negation(&self, i: usize) -> Option<usize> {
        self.0.piece_negations()[i]
    }

    /// The s-block of the generated `∇²_z c` (`z = (s, w)`).
    fn hessians<S: Scalar>(&self, s: &[S], out: &mut [S]) {
        let (ns, nz) = (self.0.ns(), self.0.ns() + self.0.nw());
        let mut full = vec![S::from_f64(0.0); self.0.piece_names().len() * nz * nz];
        self.0
            .constraint_hessians(s, &self.no_disturbance(), &mut full);
        for (block, h) in out
            .chunks_exact_mut(ns * ns)
            .zip(full.chunks_exact(nz * nz))
        {
            for j in 0..ns {
                block[j * ns..][..ns].copy_from_slice(&h[j * nz..][..ns]);
            }
        }
    }
}
