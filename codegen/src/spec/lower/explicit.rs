//! Explicit dynamics: a model with `states x[n]` gives its equations as
//! `der(x[i]) = …` items instead of bodies. The state is `s = (x, u)` and
//!
//! ```text
//! f(s, w) = (der(x), der(u)),   der(u) = 0 unless written,
//! ```
//!
//! to which the runtime adds its control v on the rows of u
//! (`ṡ = f(s, w) + G v`, `G = [0; I]`), as for the arms: u is a
//! rate-controlled state, and a piecewise-constant control entering an
//! equation additively is the rate v of a state declared as an input.
//! There are no mechanics: Γ, h and the energies are zero.

use super::Lowerer;
use crate::graph::{Id, Node};
use crate::model::{DisturbanceTarget, Dynamics, SymbolicModel};
use crate::spec::ast::{Derivative, Item, Spec};
use crate::spec::diagnostic::Diagnostics;
use crate::symbols::Sym;
use syn::Expr;
use syn::spanned::Spanned;

impl Lowerer {
    /// `der(target) = value;`: records the equation of a state or input entry.
    pub(super) fn der(&mut self, d: &Derivative) {
        if self.states.is_none() {
            self.diags.error(
                d.der,
                "`der` gives the equations of explicit dynamics: declare `states x[n];` \
                 first (a model with `coordinates` derives its equations from its bodies)",
            );
            return;
        }
        let Some(sym) = self.der_target(&d.target) else {
            return;
        };
        // An equation with errors still counts as given (its errors are
        // reported; "no equation" would be one too many).
        let value = self.scalar(&d.value);
        let value = value.unwrap_or_else(|| self.g.constant(0.0));
        if let Some((_, first)) = self.equations.get(&sym) {
            let line = first.start().line;
            let msg = format!("`der({})` is given twice (line {line})", self.entry(sym));
            self.diags.error(d.target.span(), msg);
            return;
        }
        self.equations.insert(sym, (value, d.der));
    }

    /// The state or input entry `x[i]` that `der(…)` differentiates.
    fn der_target(&mut self, target: &Expr) -> Option<Sym> {
        let not_an_entry = "`der` takes a state or input entry, such as `der(x[0])`";
        if !matches!(target, Expr::Index(_)) {
            return self.fail(target.span(), not_an_entry);
        }
        let id = self.scalar(target)?;
        match self.g.node(id) {
            Node::Var(v) => match Sym::from_var(v) {
                sym @ (Sym::Coord(_) | Sym::Input(_)) => Some(sym),
                _ => self.fail(target.span(), not_an_entry),
            },
            _ => self.fail(target.span(), not_an_entry),
        }
    }

    /// `x[0]` or `u[1]`, for messages.
    fn entry(&self, sym: Sym) -> String {
        let (array, i) = match sym {
            Sym::Coord(i) => (self.coordinates.as_ref(), i),
            Sym::Input(i) => (self.inputs.as_ref().map(|(a, _)| a), i),
            _ => (None, 0),
        };
        format!("{}[{i}]", array.map_or("?", |a| a.name.as_str()))
    }

    /// Assembles a model with `states` once every item is lowered: every
    /// state has its equation, nothing of a mechanism is declared.
    pub(super) fn explicit_dynamics(mut self, spec: &Spec) -> Result<SymbolicModel, Diagnostics> {
        for item in &spec.items {
            let (span, what) = match item {
                Item::Body(b) => (b.name.span(), "bodies"),
                Item::Payload(b) => (b.name.span(), "payloads"),
                Item::Gravity(e) => (e.span(), "gravity"),
                _ => continue,
            };
            let msg = format!(
                "explicit dynamics (`states`) have no {what}: write the equations with `der`, \
                 or declare `coordinates` to derive them from bodies"
            );
            self.diags.error(span, msg);
        }
        if self.inputs.is_none() {
            let msg = "the model declares no `inputs` (the rate-controlled states)";
            self.diags.error(spec.name.span(), msg);
        }
        if let (Some((_, target)), Some(span)) = (&self.disturbance, self.disturbance_on)
            && *target != DisturbanceTarget::Equations
        {
            let msg = "in explicit dynamics the disturbance enters where the equations \
                       use it: drop `on …`";
            self.diags.error(span, msg);
        }
        let (Some(states), Some(at)) = (self.coordinates.clone(), self.states) else {
            unreachable!("explicit dynamics are lowered only after `states`")
        };
        for i in 0..states.len {
            if !self.equations.contains_key(&Sym::Coord(i as u32)) {
                let name = &states.name;
                let msg = format!(
                    "the state `{name}[{i}]` has no equation: write `der({name}[{i}]) = …;`"
                );
                self.diags.error(at, msg);
            }
        }
        let (Some((inputs, _)), true) = (self.inputs.clone(), self.diags.is_empty()) else {
            return Err(self.diags);
        };
        let zero = self.g.constant(0.0);
        let equation = |sym: Sym| self.equations.get(&sym).map_or(zero, |&(v, _)| v);
        let f: Vec<Id> = (0..states.len as u32)
            .map(|i| equation(Sym::Coord(i)))
            .chain((0..inputs.len as u32).map(|j| equation(Sym::Input(j))))
            .collect();
        let nq = inputs.len;
        Ok(SymbolicModel {
            name: spec.name.to_string(),
            graph: self.g,
            dynamics: Dynamics::Explicit,
            coordinates: states,
            inputs,
            disturbance: self.disturbance,
            params: self.params,
            gamma: vec![zero; nq * nq],
            bias: vec![zero; nq],
            f,
            energy: [zero, zero],
            points: Vec::new(),
            payloads: Vec::new(),
            constraints: self.constraints,
        })
    }
}
