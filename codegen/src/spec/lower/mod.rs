//! Lowering a parsed spec to a [`SymbolicModel`], stage by stage: names and
//! parameters (here), bodies and payloads ([`bodies`]), constraints split
//! into smooth pieces ([`constraint`]), then the Euler–Lagrange dynamics
//! ([`dynamics`]) or, for a model with `states`, the equations as written
//! ([`explicit`]). Along the way: what positions, frames and gravity may
//! depend on ([`dependence`]) and frames that are rotations ([`rotation`]).

mod bodies;
mod constraint;
mod dependence;
mod dynamics;
mod explicit;
mod matrix3;
mod rotation;

use super::ast::{self, ArrayDecl, Item, Spec};
use super::diagnostic::Diagnostics;
use crate::graph::{Graph, Id};
use crate::mechanics::RigidBody;
use crate::model::{ArrayName, Constraint, DisturbanceTarget, Parameter, SymbolicModel};
use crate::payload::BoxPayload;
use crate::symbols::{Sym, vars};
use crate::tape::Tape;
use crate::value::Value;
use proc_macro2::Span;
use std::collections::HashMap;
use syn::spanned::Spanned;

/// What a name in a spec refers to.
pub(super) enum Entry {
    /// A value (parameter, `let`).
    Value(Value),
    /// `theta`, `torque`, `w`: indexable symbols.
    Array {
        what: &'static str,
        len: usize,
        sym: fn(u32) -> Sym,
    },
    /// A body or payload and its fields.
    Fields {
        what: &'static str,
        fields: Vec<(&'static str, Value)>,
    },
}

/// The state of lowering one spec.
pub(super) struct Lowerer {
    pub(super) g: Graph,
    pub(super) diags: Diagnostics,
    names: HashMap<String, (Entry, Span)>,
    params: Vec<Parameter>,
    coordinates: Option<ArrayName>,
    /// Where `states` names the state, for explicit dynamics (then
    /// `coordinates` holds the states x).
    states: Option<Span>,
    /// The `der` items so far: the derivative of each state or input entry
    /// and where its equation starts.
    equations: HashMap<Sym, (Id, Span)>,
    inputs: Option<(ArrayName, Span)>,
    disturbance: Option<(ArrayName, DisturbanceTarget)>,
    /// Where the disturbance's length is written.
    disturbance_len: Option<Span>,
    /// Where its target (`on …`) is written, or its name when there is none.
    disturbance_on: Option<Span>,
    gravity: Option<Vec<Id>>,
    bodies: Vec<RigidBody>,
    payloads: Vec<(
        String,
        BoxPayload,
        crate::payload::Loads,
        crate::payload::Loads,
    )>,
    constraints: Vec<Constraint>,
}

/// Lowers a parsed spec; every error is collected.
pub fn lower(spec: &Spec) -> Result<SymbolicModel, Diagnostics> {
    let mut l = Lowerer {
        g: Graph::new(),
        diags: Diagnostics::new(),
        names: HashMap::new(),
        params: Vec::new(),
        coordinates: None,
        states: None,
        equations: HashMap::new(),
        inputs: None,
        disturbance: None,
        disturbance_len: None,
        disturbance_on: None,
        gravity: None,
        bodies: Vec::new(),
        payloads: Vec::new(),
        constraints: Vec::new(),
    };
    for item in &spec.items {
        l.item(item);
    }
    if l.states.is_some() {
        l.explicit_dynamics(spec)
    } else {
        l.mechanics(spec)
    }
}

impl Lowerer {
    /// Records an error and yields `None` (so `?` stops the current lowering).
    pub(super) fn fail<T>(&mut self, span: Span, message: impl Into<String>) -> Option<T> {
        self.diags.error(span, message);
        None
    }

    pub(super) fn lookup(&self, name: &str) -> Option<&Entry> {
        self.names.get(name).map(|(e, _)| e)
    }

    fn define(&mut self, name: &syn::Ident, entry: Entry) {
        let key = name.to_string();
        if let Some((_, first)) = self.names.get(&key) {
            let line = first.start().line;
            self.diags.error(
                name.span(),
                format!("`{key}` is already defined (line {line})"),
            );
            return;
        }
        const RESERVED: [&str; 4] = ["ex", "ey", "ez", "pi"];
        if RESERVED.contains(&key.as_str()) {
            self.diags
                .error(name.span(), format!("`{key}` is a built-in name"));
            return;
        }
        self.names.insert(key, (entry, name.span()));
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Coordinates(d) => {
                if self.coordinates.is_some() {
                    self.declared_again(d, false);
                    return;
                }
                self.coordinates = Some(self.array(d, "a coordinate vector", Sym::Coord));
            }
            Item::States(d) => {
                if self.coordinates.is_some() {
                    self.declared_again(d, true);
                    return;
                }
                self.coordinates = Some(self.array(d, "a state vector", Sym::Coord));
                self.states = Some(d.name.span());
            }
            Item::Der(d) => self.der(d),
            Item::Inputs(d) => {
                if self.inputs.is_some() {
                    self.diags.error(d.name.span(), "inputs are declared twice");
                    return;
                }
                self.inputs = Some((self.array(d, "an input vector", Sym::Input), d.len_span));
            }
            Item::Disturbance(d, on) => {
                let on_span = on.as_ref().map_or(d.name.span(), |t| t.span());
                let target = match on.as_ref().map(|t| t.to_string()).as_deref() {
                    None => DisturbanceTarget::Equations,
                    Some("velocity") => DisturbanceTarget::Velocity,
                    Some("torque") => DisturbanceTarget::Torque,
                    Some(other) => {
                        self.diags.error(
                            on_span,
                            format!("unknown disturbance target `{other}` (expected `velocity` or `torque`)"),
                        );
                        return;
                    }
                };
                if self.disturbance.is_some() {
                    self.diags
                        .error(d.name.span(), "a disturbance is declared twice");
                    return;
                }
                self.disturbance = Some((
                    self.array(d, "a disturbance vector", Sym::Disturbance),
                    target,
                ));
                self.disturbance_len = Some(d.len_span);
                self.disturbance_on = Some(on_span);
            }
            Item::Parameter(ps) => {
                for p in ps {
                    self.parameter(p);
                }
            }
            Item::Let(b) => {
                let value = b.value.as_ref().and_then(|e| self.eval(e));
                if let Some(v) = value {
                    self.define(&b.name, Entry::Value(v));
                }
            }
            Item::Gravity(e) => {
                if self.gravity.is_some() {
                    self.diags.error(e.span(), "gravity is declared twice");
                } else if !self.bodies.is_empty() || !self.payloads.is_empty() {
                    self.diags
                        .error(e.span(), "declare gravity before the bodies and payloads");
                } else if let Some(v) = self.vector(e, 3) {
                    self.require_constant_gravity(&v, e.span());
                    self.gravity = Some(v);
                }
            }
            Item::Body(b) => self.body(b),
            Item::Payload(b) => self.payload(b),
            Item::Constraint(c) => self.constraint(c),
            Item::Include(lit) => self.diags.error(
                lit.span(),
                "`include` needs a spec read from a file (`include_model!`, \
                 `compile_file`), not spec text or inline tokens",
            ),
        }
    }

    /// A second `coordinates` (`states` false) or `states` (true): the same
    /// item twice, or both kinds of model at once.
    fn declared_again(&mut self, d: &ArrayDecl, states: bool) {
        let message = match (self.states.is_some(), states) {
            (false, false) => "coordinates are declared twice",
            (true, true) => "states are declared twice",
            _ => {
                "a model has either `coordinates` (dynamics derived from bodies) \
                 or `states` (explicit dynamics), not both"
            }
        };
        self.diags.error(d.name.span(), message);
    }

    fn array(&mut self, d: &ArrayDecl, what: &'static str, sym: fn(u32) -> Sym) -> ArrayName {
        self.define(
            &d.name,
            Entry::Array {
                what,
                len: d.len,
                sym,
            },
        );
        ArrayName {
            name: d.name.to_string(),
            len: d.len,
        }
    }

    fn parameter(&mut self, p: &ast::Binding) {
        let Some(e) = &p.value else {
            self.diags.error(
                p.name.span(),
                format!(
                    "parameter `{}` has no value: write `parameter {} = …;`",
                    p.name, p.name
                ),
            );
            return;
        };
        let Some(v) = self.scalar(e) else { return };
        let Some(default) = self.numeric(v, e.span()) else {
            return;
        };
        let index = self.params.len() as u32;
        self.params.push(Parameter {
            name: p.name.to_string(),
            default,
        });
        let var = self.g.var(Sym::Param(index).var());
        self.define(&p.name, Entry::Value(Value::Scalar(var)));
    }

    /// The value of a state-independent expression at the parameters' defaults.
    fn numeric(&mut self, x: Id, span: Span) -> Option<f64> {
        if self
            .foreign_symbol(&[x], dependence::is_parameter)
            .is_some()
        {
            return self.fail(
                span,
                "this must be a constant: it may only use numbers and parameters",
            );
        }
        let params = vars(Sym::Param, self.params.len());
        let defaults: Vec<f64> = self.params.iter().map(|p| p.default).collect();
        Some(Tape::new(&self.g, &[x], &params).eval_f64(&defaults)[0])
    }
}
