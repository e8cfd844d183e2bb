//! What a value may depend on.
//!
//! Positions, origins and frames are functions of θ alone: the mechanics take
//! their time derivatives along θ̇ (Ṙ = (∂R/∂θ) θ̇), so an input, disturbance
//! or payload load in them would be silently left out of the velocities.
//! Gravity and the checked constants (masses, inertias, bounds, …) are
//! functions of the parameters alone.

use super::Lowerer;
use crate::graph::{Id, Node};
use crate::symbols::Sym;
use proc_macro2::Span;

/// Whether a variable may appear in a position, origin or frame.
pub(super) fn is_geometric(s: Sym) -> bool {
    matches!(s, Sym::Coord(_) | Sym::Param(_))
}

/// Whether a variable may appear in a constant.
pub(super) fn is_parameter(s: Sym) -> bool {
    matches!(s, Sym::Param(_))
}

impl Lowerer {
    /// The first variable (in graph order) that `roots` depend on and that
    /// `allowed` rejects.
    pub(super) fn foreign_symbol(&self, roots: &[Id], allowed: fn(Sym) -> bool) -> Option<Sym> {
        let mark = self.g.reachable(roots);
        self.g
            .nodes()
            .iter()
            .zip(mark)
            .find_map(|(node, reached)| match node {
                Node::Var(v) if reached && !allowed(Sym::from_var(*v)) => Some(Sym::from_var(*v)),
                _ => None,
            })
    }

    /// Records an error unless `value` (the `what`, e.g. "the position of body
    /// `tip`", written at `span`) depends only on the coordinates and
    /// parameters; returns whether it does.
    pub(super) fn require_geometric(&mut self, value: &[Id], span: Span, what: &str) -> bool {
        let Some(s) = self.foreign_symbol(value, is_geometric) else {
            return true;
        };
        let msg = format!(
            "{what} depends on {}: positions and frames may depend only on the coordinates, \
             parameters and numbers",
            self.describe_symbol(s)
        );
        self.diags.error(span, msg);
        false
    }

    /// Records an error unless the gravity vector (written at `span`) is a
    /// constant of the parameters.
    pub(super) fn require_constant_gravity(&mut self, value: &[Id], span: Span) {
        if let Some(s) = self.foreign_symbol(value, is_parameter) {
            let msg = format!(
                "gravity depends on {}: it must be constant, using only numbers and parameters",
                self.describe_symbol(s)
            );
            self.diags.error(span, msg);
        }
    }

    /// A variable as the spec's author knows it, e.g. "`u[0]` (an input)".
    fn describe_symbol(&self, s: Sym) -> String {
        let name = |array: Option<&crate::model::ArrayName>| {
            array
                .expect("a symbol comes from indexing its declared array")
                .name
                .clone()
        };
        let coordinates = name(self.coordinates.as_ref());
        match s {
            Sym::Coord(i) => format!("`{coordinates}[{i}]` (a coordinate)"),
            Sym::Input(i) => format!(
                "`{}[{i}]` (an input)",
                name(self.inputs.as_ref().map(|(a, _)| a))
            ),
            Sym::Disturbance(i) => format!(
                "`{}[{i}]` (a disturbance)",
                name(self.disturbance.as_ref().map(|(a, _)| a))
            ),
            Sym::Velocity(i) => {
                format!(
                    "the velocity of `{coordinates}[{i}]` (through a payload's force or moment)"
                )
            }
            Sym::Acceleration(i) => format!(
                "the acceleration of `{coordinates}[{i}]` (through a payload's force or moment)"
            ),
            Sym::Param(_) | Sym::PayloadPoint(_) => {
                unreachable!(
                    "parameters are allowed everywhere; payload points reach no spec value"
                )
            }
        }
    }
}
