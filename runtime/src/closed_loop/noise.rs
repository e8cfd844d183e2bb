//! Process noise `w(t) ∈ W = E(0, Q_w)`: how a run draws it.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};

/// How the disturbance of one run is drawn, always in W. Switching counts
/// in noise periods ([`ClosedLoop`](super::ClosedLoop)'s `noise_period`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Noise {
    /// None: w ≡ 0, the nominal plant.
    Zero,
    /// Uniform in W, redrawn every `switch` periods.
    Uniform {
        /// Periods between draws.
        switch: usize,
    },
    /// On the boundary of W, redrawn every `switch` periods.
    Boundary {
        /// Periods between draws.
        switch: usize,
    },
    /// On the boundary of W, maximising the rate of `(s − q)ᵀ Q⁻¹ (s − q)`:
    /// `w ∝ Q_w Bᵀ Q⁻¹ (s − q)`, B = ∂f/∂w; for a law without a tube, as
    /// [`Noise::GreedyStrain`].
    Greedy,
    /// On the boundary of W, maximising the rate of the largest scaled
    /// strain piece c: `w ∝ Q_w Bᵀ ∇c` (random on the boundary for a model
    /// without pieces).
    GreedyStrain,
}

impl Noise {
    /// Every kind: three switching rates of uniform noise, two on the
    /// boundary, both adversaries.
    pub const MIXED: [Noise; 7] = [
        Noise::Uniform { switch: 1 },
        Noise::Uniform { switch: 5 },
        Noise::Uniform { switch: 25 },
        Noise::Boundary { switch: 1 },
        Noise::Boundary { switch: 10 },
        Noise::Greedy,
        Noise::GreedyStrain,
    ];

    /// The kinds of a named family — `uniform`, `boundary`, `adversarial`
    /// or `mixed` (all) — that a campaign cycles through; `None` for
    /// another name.
    pub fn family(name: &str) -> Option<&'static [Noise]> {
        match name {
            "uniform" => Some(&Noise::MIXED[..3]),
            "boundary" => Some(&Noise::MIXED[3..5]),
            "adversarial" => Some(&Noise::MIXED[5..]),
            "mixed" => Some(&Noise::MIXED),
            _ => None,
        }
    }
}

/// The ellipsoid `W = E(0, Q_w)`, and draws from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Disturbance {
    shape: DMatrix<f64>,
    /// Cholesky factor L of Q_w: W = {L u : ‖u‖ ≤ 1}.
    factor: DMatrix<f64>,
}

impl Disturbance {
    /// W for Q_w (NW × NW, row-major); `None` unless Q_w is positive definite.
    pub fn new(shape: &[f64]) -> Option<Disturbance> {
        let nw = (shape.len() as f64).sqrt().round() as usize;
        if nw * nw != shape.len() {
            return None;
        }
        let shape = DMatrix::from_row_slice(nw, nw, shape);
        let factor = shape.clone().cholesky()?.unpack();
        Some(Disturbance { shape, factor })
    }

    /// A point of W: uniform, or on its boundary.
    pub fn draw(&self, r: &mut impl Rng, boundary: bool) -> Vec<f64> {
        let nw = self.shape.nrows();
        loop {
            let u = DVector::from_fn(nw, |_, _| r.random_range(-1.0..1.0));
            let norm = u.norm();
            if norm > 1e-3 && norm <= 1.0 {
                let u = if boundary { u / norm } else { u };
                return (&self.factor * u).as_slice().to_vec();
            }
        }
    }

    /// `Q_w g / √(gᵀ Q_w g)`: the point of W's boundary furthest along g
    /// (a random boundary point if g = 0).
    pub fn along(&self, g: &[f64], r: &mut impl Rng) -> Vec<f64> {
        let g = DVector::from_column_slice(g);
        let qg = &self.shape * &g;
        let norm = g.dot(&qg).max(0.0).sqrt();
        if norm > 0.0 {
            (qg / norm).as_slice().to_vec()
        } else {
            self.draw(r, true)
        }
    }
}
