//! The typed syntax tree of a spec file (see `docs/spec-language.md`).
//!
//! Expressions stay [`syn::Expr`]s: a spec is Rust-token syntax, and the
//! lowering step interprets the few expression forms it allows.

use proc_macro2::Span;
use syn::{Expr, Ident, LitStr};

/// A whole spec: `model Name { items }`.
#[derive(Debug)]
pub struct Spec {
    /// The model's name (becomes the generated type's name).
    pub name: Ident,
    /// The items, in source order.
    pub items: Vec<Item>,
}

/// The items of an included file: declarations without `model Name { }`.
#[derive(Debug)]
pub struct Items(pub Vec<Item>);

/// One declaration inside `model { … }`.
// Built once per spec; boxing the larger variants would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Item {
    /// `coordinates theta[3];` — generalised coordinates θ (θ̇, θ̈ implied).
    Coordinates(ArrayDecl),
    /// `inputs torque[3];` — generalised forces u acting on the coordinates.
    Inputs(ArrayDecl),
    /// `states x[2];` — the state x of explicit dynamics (instead of
    /// coordinates and bodies), each entry given by a `der` item.
    States(ArrayDecl),
    /// `disturbance w[3] on velocity;` — additive disturbance w and its
    /// target; without `on` in explicit dynamics, whose equations use w.
    Disturbance(ArrayDecl, Option<Ident>),
    /// `parameter g = 9.81, m1 = 1.39;` — named constants with defaults.
    Parameter(Vec<Binding>),
    /// `gravity = -g * ez;` — the gravitational acceleration (world frame).
    Gravity(Expr),
    /// `let S12 = rot_z(theta[0]) * rot_x(theta[1]);`
    Let(Binding),
    /// `body link1 { mass: …, inertia: …, position: …, frame: … }`
    Body(Block),
    /// `payload plate: box { density: …, origin: …, frame: …, x: a..b, … }`
    Payload(Block),
    /// `constraint sigma_x = lhs <= rhs;`
    Constraint(Constraint),
    /// `der(x[0]) = x[1];` — one equation of explicit dynamics.
    Der(Derivative),
    /// `include "arm.vitrum";` — the items of another file, in place; the
    /// path is relative to the including file's directory.
    Include(LitStr),
}

/// `name[len]`.
#[derive(Debug)]
pub struct ArrayDecl {
    /// The declared name.
    pub name: Ident,
    /// Its length.
    pub len: usize,
    /// Where the length is written.
    pub len_span: Span,
}

/// `name = value` (a `let` or one parameter; a parameter may lack a value,
/// which is reported when the spec is lowered).
#[derive(Debug)]
pub struct Binding {
    /// The bound name.
    pub name: Ident,
    /// The value.
    pub value: Option<Expr>,
}

/// `keyword name[: shape] { field: value, … }` (bodies and payloads).
#[derive(Debug)]
pub struct Block {
    /// The block's name.
    pub name: Ident,
    /// The payload's shape (`box`); `None` for bodies.
    pub shape: Option<Ident>,
    /// The fields in source order.
    pub fields: Vec<Field>,
    /// The closing brace (where "missing field" errors point).
    pub close: Span,
}

/// `name: value` inside a block.
#[derive(Debug)]
pub struct Field {
    /// The field's name.
    pub name: Ident,
    /// Its value.
    pub value: Expr,
}

/// `constraint name = lhs <= rhs;`
#[derive(Debug)]
pub struct Constraint {
    /// The constraint's name.
    pub name: Ident,
    /// The constrained quantity (may contain `abs` terms).
    pub lhs: Expr,
    /// The bound (an expression of parameters).
    pub rhs: Expr,
}

/// `der(target) = value;`: the time derivative of a state or input entry.
#[derive(Debug)]
pub struct Derivative {
    /// The keyword `der` (where errors about the whole item point).
    pub der: Span,
    /// The differentiated entry, as written (`x[0]`).
    pub target: Expr,
    /// Its derivative.
    pub value: Expr,
}
