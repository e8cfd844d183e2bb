//! Lowering a parsed spec to a [`Model`]: names, bodies, payloads,
//! constraints, then the mechanics.

use super::ast::{self, ArrayDecl, Block, Item, Spec};
use super::diagnostic::Diagnostics;
use crate::graph::{Graph, Id};
use crate::mechanics::{self, RigidBody};
use crate::model::{
    ArrayName, Constraint, DisturbanceTarget, Model, Parameter, PayloadLoads, Piece,
};
use crate::payload::BoxPayload;
use crate::symbols::{Sym, vars};
use crate::tape::Tape;
use crate::value::{self, Matrix, Value};
use proc_macro2::Span;
use std::collections::HashMap;
use syn::spanned::Spanned;
use syn::{BinOp, Expr};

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
    inputs: Option<(ArrayName, Span)>,
    disturbance: Option<(ArrayName, DisturbanceTarget)>,
    /// Where the disturbance's length is written.
    disturbance_len: Option<Span>,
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
pub fn lower(spec: &Spec) -> Result<Model, Diagnostics> {
    let mut l = Lowerer {
        g: Graph::new(),
        diags: Diagnostics::new(),
        names: HashMap::new(),
        params: Vec::new(),
        coordinates: None,
        inputs: None,
        disturbance: None,
        disturbance_len: None,
        gravity: None,
        bodies: Vec::new(),
        payloads: Vec::new(),
        constraints: Vec::new(),
    };
    for item in &spec.items {
        l.item(item);
    }
    l.finish(spec)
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
                    self.diags
                        .error(d.name.span(), "coordinates are declared twice");
                    return;
                }
                self.coordinates = Some(self.array(d, "a coordinate vector", Sym::Coord));
            }
            Item::Inputs(d) => {
                if self.inputs.is_some() {
                    self.diags.error(d.name.span(), "inputs are declared twice");
                    return;
                }
                self.inputs = Some((self.array(d, "an input vector", Sym::Input), d.len_span));
            }
            Item::Disturbance(d, target) => {
                let target = match target.to_string().as_str() {
                    "velocity" => DisturbanceTarget::Velocity,
                    "torque" => DisturbanceTarget::Torque,
                    other => {
                        self.diags.error(
                            target.span(),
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
                    self.gravity = Some(v);
                }
            }
            Item::Body(b) => self.body(b),
            Item::Payload(b) => self.payload(b),
            Item::Constraint(c) => self.constraint(c),
        }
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
        let params = vars(Sym::Param, self.params.len());
        let mark = self.g.reachable(&[x]);
        let state_dependent = self.g.nodes().iter().enumerate().any(|(i, n)| {
            mark[i] && matches!(n, crate::graph::Node::Var(v) if !params.contains(v))
        });
        if state_dependent {
            return self.fail(
                span,
                "this must be a constant: it may only use numbers and parameters",
            );
        }
        let defaults: Vec<f64> = self.params.iter().map(|p| p.default).collect();
        Some(Tape::new(&self.g, &[x], &params).eval_f64(&defaults)[0])
    }

    fn fields<'b>(
        &mut self,
        b: &'b Block,
        allowed: &[&str],
        required: &[&str],
    ) -> HashMap<String, &'b Expr> {
        let kind = if b.shape.is_some() { "payload" } else { "body" };
        let mut out = HashMap::new();
        for f in &b.fields {
            let key = f.name.to_string();
            if !allowed.contains(&key.as_str()) {
                self.diags.error(
                    f.name.span(),
                    format!(
                        "unknown {kind} field `{key}` (expected one of: {})",
                        allowed.join(", ")
                    ),
                );
            } else if out.insert(key.clone(), &f.value).is_some() {
                self.diags
                    .error(f.name.span(), format!("field `{key}` is given twice"));
            }
        }
        for r in required {
            if !out.contains_key(*r) {
                let msg = format!(
                    "{kind} `{}` has no `{r}` (required: {})",
                    b.name,
                    required.join(", ")
                );
                self.diags.error(b.name.span(), msg);
            }
        }
        out
    }

    fn gravity(&mut self) -> Vec<Id> {
        let zero = self.g.constant(0.0);
        self.gravity.clone().unwrap_or(vec![zero; 3])
    }

    fn body(&mut self, b: &Block) {
        let f = self.fields(
            b,
            &["mass", "inertia", "position", "frame"],
            &["mass", "position"],
        );
        if f.contains_key("inertia") && !f.contains_key("frame") {
            self.diags.error(
                b.name.span(),
                format!("`{}` has an inertia but no `frame`", b.name),
            );
        }
        let mass = f.get("mass").and_then(|e| self.positive(e, "mass"));
        let position = f.get("position").and_then(|e| self.vector(e, 3));
        let frame = match f.get("frame") {
            Some(e) => self.matrix(e, 3),
            None => {
                let one = self.g.constant(1.0);
                Some(value::diag(&mut self.g, &[one; 3]))
            }
        };
        let inertia = match f.get("inertia") {
            Some(e) => self.inertia(e),
            None => {
                let zero = self.g.constant(0.0);
                Some(value::diag(&mut self.g, &[zero; 3]))
            }
        };
        let (Some(mass), Some(position), Some(frame), Some(inertia)) =
            (mass, position, frame, inertia)
        else {
            return;
        };
        let fields = vec![
            ("mass", Value::Scalar(mass)),
            ("position", Value::Vector(position.clone())),
            ("frame", Value::Matrix(frame.clone())),
            ("inertia", Value::Matrix(inertia.clone())),
        ];
        self.define(
            &b.name,
            Entry::Fields {
                what: "a body",
                fields,
            },
        );
        self.bodies.push(RigidBody {
            mass,
            inertia,
            position,
            frame,
        });
    }

    /// A constant that must be positive at the defaults.
    fn positive(&mut self, e: &Expr, what: &str) -> Option<Id> {
        let x = self.scalar(e)?;
        let v = self.numeric(x, e.span())?;
        if v > 0.0 {
            Some(x)
        } else {
            self.fail(
                e.span(),
                format!("the {what} must be positive; at the defaults it is {v}"),
            )
        }
    }

    /// A constant, symmetric positive definite 3×3 inertia.
    fn inertia(&mut self, e: &Expr) -> Option<Matrix> {
        let m = self.matrix(e, 3)?;
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = self.numeric(m.at(i, j), e.span())?;
            }
        }
        let symmetric = (0..3).all(|i| (0..3).all(|j| a[i][j] == a[j][i]));
        // Leading principal minors (Sylvester's criterion).
        let m1 = a[0][0];
        let m2 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let m3 = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        if !symmetric || m1 <= 0.0 || m2 <= 0.0 || m3 <= 0.0 {
            return self.fail(
                e.span(),
                format!(
                    "the inertia must be symmetric positive definite; at the defaults it is {a:?}"
                ),
            );
        }
        Some(m)
    }

    fn payload(&mut self, b: &Block) {
        let all = ["density", "origin", "frame", "x", "y", "z"];
        let f = self.fields(b, &all, &all);
        let density = f.get("density").and_then(|e| self.positive(e, "density"));
        let origin = f.get("origin").and_then(|e| self.vector(e, 3));
        let frame = f.get("frame").and_then(|e| self.matrix(e, 3));
        let extent: Vec<Option<[Id; 2]>> = ["x", "y", "z"]
            .iter()
            .map(|k| f.get(*k).and_then(|e| self.range(e)))
            .collect();
        let (Some(density), Some(origin), Some(frame), Some(x), Some(y), Some(z)) =
            (density, origin, frame, extent[0], extent[1], extent[2])
        else {
            return;
        };
        let gravity = self.gravity();
        let n = self.coordinates.as_ref().map_or(0, |c| c.len);
        let payload = BoxPayload {
            density,
            origin,
            frame,
            extent: [x, y, z],
        };
        let body = payload.rigid_body(&mut self.g);
        let loads = payload.loads(&mut self.g, &gravity, n);
        let integrands = payload.load_integrands(&mut self.g, &gravity, n);
        let fields = vec![
            ("mass", Value::Scalar(body.mass)),
            ("centroid", Value::Vector(body.position.clone())),
            ("origin", Value::Vector(payload.origin.clone())),
            ("frame", Value::Matrix(payload.frame.clone())),
            ("force", Value::Vector(loads.force.clone())),
            ("moment", Value::Vector(loads.moment.clone())),
        ];
        self.define(
            &b.name,
            Entry::Fields {
                what: "a payload",
                fields,
            },
        );
        self.bodies.push(body);
        self.payloads
            .push((b.name.to_string(), payload, loads, integrands));
    }

    /// `lo..hi` with constant bounds, `lo < hi` at the defaults.
    fn range(&mut self, e: &Expr) -> Option<[Id; 2]> {
        let Expr::Range(r) = e else {
            return self.fail(e.span(), "expected a range `lower..upper`");
        };
        let (Some(lo), Some(hi)) = (&r.start, &r.end) else {
            return self.fail(e.span(), "a range needs both bounds: `lower..upper`");
        };
        let (lo, hi) = (self.scalar(lo), self.scalar(hi));
        let (lo, hi) = (lo?, hi?);
        let (a, b) = (self.numeric(lo, e.span())?, self.numeric(hi, e.span())?);
        if a < b {
            Some([lo, hi])
        } else {
            self.fail(e.span(), format!("empty range: {a} is not below {b}"))
        }
    }

    fn constraint(&mut self, c: &ast::Constraint) {
        let mut terms = Vec::new();
        let smooth = self.abs_sum(&c.lhs, 1.0, &mut terms);
        let bound = self
            .scalar(&c.rhs)
            .and_then(|b| self.numeric(b, c.rhs.span()).map(|_| b));
        let (Some(smooth), Some(bound)) = (smooth, bound) else {
            return;
        };
        if terms.len() > 4 {
            self.diags.error(
                c.lhs.span(),
                "at most 4 `abs` terms per constraint (2⁴ smooth pieces)",
            );
            return;
        }
        let g = &mut self.g;
        let abs_terms: Vec<Id> = terms
            .iter()
            .map(|&(w, a)| {
                let m = g.abs(a);
                g.prod(w, m)
            })
            .collect();
        let all: Vec<Id> = std::iter::once(smooth).chain(abs_terms).collect();
        let measure = g.sum_all(all);
        let name = c.name.to_string();
        let pieces = (0..1usize << terms.len())
            .map(|signs| {
                let mut v = g.diff(smooth, bound);
                let mut label = String::new();
                for (k, &(w, a)) in terms.iter().enumerate() {
                    let wa = g.prod(w, a);
                    let negative = signs >> (terms.len() - 1 - k) & 1 == 1;
                    v = if negative {
                        g.diff(v, wa)
                    } else {
                        g.sum(v, wa)
                    };
                    label.push(if negative { '-' } else { '+' });
                }
                let name = if terms.is_empty() {
                    name.clone()
                } else {
                    format!("{name}[{label}]")
                };
                Piece { name, value: v }
            })
            .collect();
        if let Some((_, first)) = self.names.get(&name) {
            let line = first.start().line;
            self.diags.error(
                c.name.span(),
                format!("`{name}` is already defined (line {line})"),
            );
        } else if self.constraints.iter().any(|k| k.name == name) {
            self.diags.error(
                c.name.span(),
                format!("constraint `{name}` is already defined"),
            );
        }
        self.constraints.push(Constraint {
            name,
            measure,
            bound,
            pieces,
        });
    }

    /// Splits `sign · e` into smooth part + Σ wₖ |aₖ| (`terms` gets `(wₖ, aₖ)`);
    /// weights must be constant and positive, so that the sum is convex in
    /// the aₖ and `≤ bound` is equivalent to its 2ᴷ smooth pieces.
    fn abs_sum(&mut self, e: &Expr, sign: f64, terms: &mut Vec<(Id, Id)>) -> Option<Id> {
        match e {
            Expr::Paren(p) => self.abs_sum(&p.expr, sign, terms),
            Expr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => {
                self.abs_sum(&u.expr, -sign, terms)
            }
            Expr::Binary(b) if matches!(b.op, BinOp::Add(_) | BinOp::Sub(_)) => {
                let rsign = if matches!(b.op, BinOp::Sub(_)) {
                    -sign
                } else {
                    sign
                };
                let l = self.abs_sum(&b.left, sign, terms);
                let r = self.abs_sum(&b.right, rsign, terms);
                let (l, r) = (l?, r?);
                Some(self.g.sum(l, r))
            }
            Expr::Binary(b) if contains_abs(e) && matches!(b.op, BinOp::Mul(_) | BinOp::Div(_)) => {
                // weight · abs(…), abs(…) · weight or abs(…) / weight
                let div = matches!(b.op, BinOp::Div(_));
                let (abs_side, weight_side) = if contains_abs(&b.left) {
                    (&b.left, &b.right)
                } else {
                    (&b.right, &b.left)
                };
                if div && contains_abs(&b.right) || contains_abs(weight_side) {
                    return self.not_smooth(e);
                }
                let w = self.scalar(weight_side)?;
                let wv = self.numeric(w, weight_side.span())?;
                if wv == 0.0 {
                    return self.fail(weight_side.span(), "this weight is zero at the defaults");
                }
                // sign · w · (smooth + Σ c|x|) = |w| · (sign' · smooth + Σ sign'·c|x|)
                // with sign' = sign · sgn(w): recurse with sign', scale by |w|.
                let g = &mut self.g;
                let w = if div {
                    let one = g.constant(1.0);
                    g.quot(one, w)
                } else {
                    w
                };
                let abs_w = if wv < 0.0 { g.neg(w) } else { w };
                let before = terms.len();
                let s = self.abs_sum(abs_side, sign * wv.signum(), terms)?;
                let g = &mut self.g;
                for t in &mut terms[before..] {
                    t.0 = g.prod(abs_w, t.0);
                }
                Some(g.prod(abs_w, s))
            }
            Expr::Call(c) if is_call(c, "abs") => {
                if sign < 0.0 {
                    return self.fail(
                        e.span(),
                        "this constraint cannot be split into smooth pieces: with a negative weight, \
                         `abs(a)` makes it an either-or of the `±a` pieces instead of all of them \
                         (`abs` terms need positive weights)",
                    );
                }
                if c.args.len() != 1 {
                    return self.fail(c.span(), "`abs` takes 1 argument");
                }
                let arg = &c.args[0];
                if contains_abs(arg) {
                    return self.not_smooth(e);
                }
                let a = self.scalar(arg)?;
                let one = self.g.constant(1.0);
                terms.push((one, a));
                Some(self.g.constant(0.0))
            }
            _ if contains_abs(e) => self.not_smooth(e),
            _ => {
                let v = self.scalar(e)?;
                Some(if sign < 0.0 { self.g.neg(v) } else { v })
            }
        }
    }

    fn not_smooth<T>(&mut self, e: &Expr) -> Option<T> {
        self.fail(
            e.span(),
            "this constraint cannot be split into smooth pieces: `abs` may only appear in a sum \
             of terms `weight * abs(…)` or `abs(…) / weight` with constant positive weights",
        )
    }

    /// Assembles the model once every item is lowered.
    fn finish(mut self, spec: &Spec) -> Result<Model, Diagnostics> {
        let whole = spec.name.span();
        let n = self.coordinates.as_ref().map_or(0, |c| c.len);
        if self.coordinates.is_none() {
            self.diags
                .error(whole, "the model declares no `coordinates`");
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
        let model = Model {
            name: spec.name.to_string(),
            graph: self.g,
            coordinates,
            inputs,
            disturbance: self.disturbance,
            params: self.params,
            gamma,
            bias,
            f,
            energy: [ek, ep],
            payloads,
            constraints,
        };
        Ok(model)
    }
}

fn is_call(c: &syn::ExprCall, name: &str) -> bool {
    matches!(&*c.func, Expr::Path(p) if p.path.is_ident(name))
}

/// Whether `abs(…)` occurs anywhere in `e`.
fn contains_abs(e: &Expr) -> bool {
    use syn::visit::Visit;
    struct Finder(bool);
    impl<'a> Visit<'a> for Finder {
        fn visit_expr_call(&mut self, c: &'a syn::ExprCall) {
            self.0 |= is_call(c, "abs");
            syn::visit::visit_expr_call(self, c);
        }
    }
    let mut f = Finder(false);
    f.visit_expr(e);
    f.0
}
