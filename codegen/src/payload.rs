//! A box payload: its mass properties and the loads it puts on its clamp.
//!
//! A payload point with body coordinates `r ∈ [x₀,x₁]×[y₀,y₁]×[z₀,z₁]` sits at
//! `R̂(θ, r) = o(θ) + S(θ) r`. Its non-gravitational acceleration
//! `a(r) = ö + S̈ r − g⃗` is affine in r, so the loads at the clamp point
//! `R̂₀ = o` are polynomial integrals, computed **exactly** from the box's
//! moments `V = ∫dr`, `m₁ = ∫r dr`, `m₂ = ∫r rᵀ dr`:
//!
//! ```text
//! F = ρ ∫ a dr              = ρ (V (ö − g⃗) + S̈ m₁)
//! M = ρ ∫ (S r) × a dr      = ρ ((S m₁) × (ö − g⃗) + Σₖₗ m₂ₖₗ (S eₖ) × (S̈ eₗ))
//! ```

use crate::graph::{Graph, Id};
use crate::mechanics::{RigidBody, time_derivative};
use crate::symbols::Sym;
use crate::value::{self, Matrix};

/// A box of uniform density attached to a frame.
#[derive(Clone, Debug)]
pub struct BoxPayload {
    /// Density ρ.
    pub density: Id,
    /// Origin o(θ) of the box's body coordinates (the clamp point).
    pub origin: Vec<Id>,
    /// Frame S(θ), box to world.
    pub frame: Matrix,
    /// `[lower, upper]` of each body coordinate.
    pub extent: [[Id; 2]; 3],
}

/// The loads of a payload on its clamp, world frame.
#[derive(Clone, Debug)]
pub struct Loads {
    /// Force F the clamp exerts on the payload.
    pub force: Vec<Id>,
    /// Moment M about the clamp point.
    pub moment: Vec<Id>,
}

impl BoxPayload {
    fn volume(&self, g: &mut Graph) -> Id {
        let sides: Vec<Id> = self
            .extent
            .iter()
            .map(|[a, b]| g.difference(*b, *a))
            .collect();
        let p = g.prod(sides[0], sides[1]);
        g.prod(p, sides[2])
    }

    /// Centre of the box in body coordinates.
    fn centre(&self, g: &mut Graph) -> Vec<Id> {
        let half = g.constant(0.5);
        self.extent
            .iter()
            .map(|[a, b]| {
                let s = g.sum(*a, *b);
                g.prod(half, s)
            })
            .collect()
    }

    /// The box's eight corners in world coordinates, `o + S (x, y, z)` with
    /// each coordinate at its lower or upper end (x slowest): 24 entries.
    pub fn corners(&self, g: &mut Graph) -> Vec<Id> {
        let mut out = Vec::with_capacity(24);
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    let r = [self.extent[0][a], self.extent[1][b], self.extent[2][c]];
                    let sr = value::matvec(g, &self.frame, &r);
                    out.extend(value::combine(g, &self.origin, &sr, false));
                }
            }
        }
        out
    }

    /// Mass `ρV`.
    pub fn mass(&self, g: &mut Graph) -> Id {
        let v = self.volume(g);
        g.prod(self.density, v)
    }

    /// The box as a rigid body: centroid `o + S c`, inertia about the
    /// centroid `(m/12) diag(L_y² + L_z², L_x² + L_z², L_x² + L_y²)`.
    pub fn rigid_body(&self, g: &mut Graph) -> RigidBody {
        let mass = self.mass(g);
        let c = self.centre(g);
        let sc = value::matvec(g, &self.frame, &c);
        let position = value::combine(g, &self.origin, &sc, false);
        let sq: Vec<Id> = self
            .extent
            .iter()
            .map(|[a, b]| {
                let l = g.difference(*b, *a);
                g.powi(l, 2)
            })
            .collect();
        let twelfth = {
            let twelve = g.constant(12.0);
            g.quot(mass, twelve)
        };
        let moments: Vec<Id> = [(1, 2), (0, 2), (0, 1)]
            .iter()
            .map(|&(i, j)| {
                let s = g.sum(sq[i], sq[j]);
                g.prod(twelfth, s)
            })
            .collect();
        let inertia = value::diag(g, &moments);
        RigidBody {
            mass,
            inertia,
            position,
            frame: self.frame.clone(),
        }
    }

    /// `ö − g⃗` and `S̈`, with θ̈ as `Acceleration` placeholders.
    fn accelerations(&self, g: &mut Graph, gravity: &[Id], n: usize) -> (Vec<Id>, Matrix) {
        let od = time_derivative(g, &self.origin, n);
        let odd = time_derivative(g, &od, n);
        let a0 = value::combine(g, &odd, gravity, true);
        let sd = time_derivative(g, &self.frame.data, n);
        let sdd = time_derivative(g, &sd, n);
        (a0, Matrix::new(3, 3, sdd))
    }

    /// F and M by exact integration over the box.
    pub fn loads(&self, g: &mut Graph, gravity: &[Id], n: usize) -> Loads {
        let (a0, sdd) = self.accelerations(g, gravity, n);
        let v = self.volume(g);
        let c = self.centre(g);
        let m1 = value::scale(g, v, &c);
        // m₂ₖₗ = V cₖ cₗ off the diagonal, V (x₁³ − x₀³) / (3 (x₁ − x₀)) on it.
        let m2 = |g: &mut Graph, k: usize, l: usize| -> Id {
            if k != l {
                let p = g.prod(c[k], c[l]);
                return g.prod(v, p);
            }
            let [a, b] = self.extent[k];
            let (a3, b3) = (g.powi(a, 3), g.powi(b, 3));
            let num = g.difference(b3, a3);
            let len = g.difference(b, a);
            let three = g.constant(3.0);
            let den = g.prod(three, len);
            let mean_sq = g.quot(num, den);
            g.prod(v, mean_sq)
        };

        let va0 = value::scale(g, v, &a0);
        let sddm1 = value::matvec(g, &sdd, &m1);
        let f = value::combine(g, &va0, &sddm1, false);
        let force = value::scale(g, self.density, &f);

        let sm1 = value::matvec(g, &self.frame, &m1);
        let mut m = value::cross(g, &sm1, &a0);
        for k in 0..3 {
            let sk = self.frame.column(k);
            for l in 0..3 {
                let w = m2(g, k, l);
                let cr = value::cross(g, &sk, &sdd.column(l));
                let term = value::scale(g, w, &cr);
                m = value::combine(g, &m, &term, false);
            }
        }
        let moment = value::scale(g, self.density, &m);
        Loads { force, moment }
    }

    /// The integrands `ρ a(r)` and `ρ (S r) × a(r)` at the symbolic point
    /// `r = (PayloadPoint(0), PayloadPoint(1), PayloadPoint(2))` (for checking
    /// the exact integrals against quadrature).
    pub fn load_integrands(&self, g: &mut Graph, gravity: &[Id], n: usize) -> Loads {
        let (a0, sdd) = self.accelerations(g, gravity, n);
        let r: Vec<Id> = (0..3).map(|k| g.var(Sym::PayloadPoint(k).var())).collect();
        let sddr = value::matvec(g, &sdd, &r);
        let a = value::combine(g, &a0, &sddr, false);
        let sr = value::matvec(g, &self.frame, &r);
        let sr_a = value::cross(g, &sr, &a);
        Loads {
            force: value::scale(g, self.density, &a),
            moment: value::scale(g, self.density, &sr_a),
        }
    }
}
