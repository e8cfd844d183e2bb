//! The meaning of the graph's variables.
//!
//! A [`Sym`] is encoded in a `Var`'s `u32` as `kind · 2²⁴ + index`, so that
//! every kind can grow independently while a spec is lowered.

/// What a graph variable stands for.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Sym {
    /// Coordinate θᵢ.
    Coord(u32),
    /// Velocity θ̇ᵢ.
    Velocity(u32),
    /// Input (generalised force) uᵢ.
    Input(u32),
    /// Disturbance wᵢ.
    Disturbance(u32),
    /// Acceleration θ̈ᵢ: a placeholder until the dynamics are known, then
    /// replaced by the i-th component of `Γ⁻¹(h + u)`.
    Acceleration(u32),
    /// Parameter number i (a field of the generated `Params`).
    Param(u32),
    /// Body coordinate rᵢ of a payload point (only in the load integrand).
    PayloadPoint(u32),
}

const SHIFT: u32 = 24;

impl Sym {
    /// The variable number in the graph.
    pub fn var(self) -> u32 {
        let (kind, i) = match self {
            Sym::Coord(i) => (0, i),
            Sym::Velocity(i) => (1, i),
            Sym::Input(i) => (2, i),
            Sym::Disturbance(i) => (3, i),
            Sym::Acceleration(i) => (4, i),
            Sym::Param(i) => (5, i),
            Sym::PayloadPoint(i) => (6, i),
        };
        debug_assert!(i < 1 << SHIFT);
        (kind << SHIFT) | i
    }

    /// The symbol behind a variable number.
    pub fn from_var(v: u32) -> Sym {
        let i = v & ((1 << SHIFT) - 1);
        match v >> SHIFT {
            0 => Sym::Coord(i),
            1 => Sym::Velocity(i),
            2 => Sym::Input(i),
            3 => Sym::Disturbance(i),
            4 => Sym::Acceleration(i),
            5 => Sym::Param(i),
            6 => Sym::PayloadPoint(i),
            k => panic!("unknown symbol kind {k}"),
        }
    }
}

/// The variables of `kind` for indices `0..n`.
pub fn vars(kind: fn(u32) -> Sym, n: usize) -> Vec<u32> {
    (0..n as u32).map(|i| kind(i).var()).collect()
}
