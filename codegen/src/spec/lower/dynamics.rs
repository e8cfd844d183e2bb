//! Assembling the model once every item is lowered: the checks that need
//! the whole spec, the Euler–Lagrange dynamics, and θ̈ substituted by them
//! in the payload loads and the constraints.

use super::Lowerer;
use crate::graph::Id;
use crate::mechanics;
use crate::model::{Constraint, DisturbanceTarget, Dynamics, PayloadLoads, Piece, SymbolicModel};
use crate::spec::ast::{Item, Spec};
use crate::spec::diagnostic::Diagnostics;
use crate::symbols::Sym;

impl Lowerer {
    /// Assembles a mechanism once every item is lowered.
    pub(super) fn mechanics(mut self, spec: &Spec) -> Result<SymbolicModel, Diagnostics> {
        let whole = spec.name.span();
        let n = self.coordinates.as_ref().map_or(0, |c| c.len);
        if self.coordinates.is_none() {
            self.diags.error(
                whole,
                "the model declares no `coordinates` (dynamics derived from bodies) \
                 or `states` (explicit dynamics)",
            );
        }
        if let (Some((_, DisturbanceTarget::Equations)), Some(span)) =
            (&self.disturbance, self.disturbance_on)
        {
            let msg = "say where the disturbance enters the mechanics: \
                       `on velocity` (θ' = θ̇ + w) or `on torque` (Γθ̈ = h + u + w)";
            self.diags.error(span, msg);
        }
        match &self.inputs {
            Some((i, span)) if i.len != n => {
                let msg = format!(
                    "{} inputs for {n} coordinates: one generalised force per coordinate",
                    i.len
                );
                self.diags.error(*span, msg);
            }
            Some(_) => {}
            None => self.diags.error(whole, "the model declares no `inputs`"),
        }
        if let (Some((d, _)), Some(span)) = (&self.disturbance, self.disturbance_len)
            && d.len != n
        {
            let msg = format!(
                "the disturbance `{}` has {} entries for {n} coordinates: one per coordinate",
                d.name, d.len
            );
            self.diags.error(span, msg);
        }
        // Only when none is written: a body with errors has been reported.
        if !spec
            .items
            .iter()
            .any(|i| matches!(i, Item::Body(_) | Item::Payload(_)))
        {
            self.diags.error(whole, "the model has no bodies");
        }
        let (Some(coordinates), Some((inputs, _)), true) = (
            self.coordinates.clone(),
            self.inputs.clone(),
            self.diags.is_empty(),
        ) else {
            return Err(self.diags);
        };
        let gravity = self.gravity();
        let g = &mut self.g;
        let (ek, ep) = mechanics::energies(g, &self.bodies, &gravity, n);
        let (gamma, bias) = mechanics::euler_lagrange(g, ek, ep, n);
        let mut rhs = bias.clone();
        for i in 0..n as u32 {
            let mut force = g.var(Sym::Input(i).var());
            if let Some((_, DisturbanceTarget::Torque)) = self.disturbance {
                let w = g.var(Sym::Disturbance(i).var());
                force = g.sum(force, w);
            }
            rhs[i as usize] = g.sum(rhs[i as usize], force);
        }
        let accel = mechanics::solve_spd(g, &gamma, &rhs);
        let mut f = Vec::with_capacity(3 * n);
        for i in 0..n as u32 {
            let mut v = g.var(Sym::Velocity(i).var());
            if let Some((_, DisturbanceTarget::Velocity)) = self.disturbance {
                let w = g.var(Sym::Disturbance(i).var());
                v = g.sum(v, w);
            }
            f.push(v);
        }
        f.extend(&accel);
        f.extend(std::iter::repeat_n(g.constant(0.0), n));

        // Replace the θ̈ placeholders in loads and constraints by the dynamics.
        let mut roots = Vec::new();
        for (_, _, loads, integrands) in &self.payloads {
            for l in [loads, integrands] {
                roots.extend(&l.force);
                roots.extend(&l.moment);
            }
        }
        for c in &self.constraints {
            roots.push(c.measure);
            roots.extend(c.pieces.iter().map(|p| p.value));
        }
        let subst = |v: u32| match Sym::from_var(v) {
            Sym::Acceleration(i) => Some(accel[i as usize]),
            _ => None,
        };
        let mut mapped = g.substitute(&roots, subst).into_iter();
        let mut take = |k: usize| -> Vec<Id> { mapped.by_ref().take(k).collect() };
        let payloads = self
            .payloads
            .iter()
            .map(|(name, p, _, _)| {
                let mut loads = || crate::payload::Loads {
                    force: take(3),
                    moment: take(3),
                };
                PayloadLoads {
                    name: name.clone(),
                    loads: loads(),
                    integrands: loads(),
                    extent: p.extent,
                }
            })
            .collect();
        let constraints = self
            .constraints
            .iter()
            .map(|c| {
                let measure = take(1)[0];
                let values = take(c.pieces.len());
                let pieces = c
                    .pieces
                    .iter()
                    .zip(values)
                    .map(|(p, value)| Piece {
                        name: p.name.clone(),
                        value,
                        negation: p.negation,
                    })
                    .collect();
                Constraint {
                    name: c.name.clone(),
                    measure,
                    bound: c.bound,
                    pieces,
                }
            })
            .collect();
        let mut points: Vec<Id> = self
            .bodies
            .iter()
            .flat_map(|b| b.position.clone())
            .collect();
        for (_, p, _, _) in &self.payloads {
            points.extend(p.corners(&mut self.g));
        }
        let model = SymbolicModel {
            name: spec.name.to_string(),
            graph: self.g,
            dynamics: Dynamics::Mechanical,
            coordinates,
            inputs,
            disturbance: self.disturbance,
            params: self.params,
            gamma,
            bias,
            f,
            energy: [ek, ep],
            points,
            payloads,
            constraints,
        };
        Ok(model)
    }
}
