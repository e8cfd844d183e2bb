//! Bodies and box payloads: their fields, checked constants (positive
//! masses and densities, positive definite inertias, non-empty ranges),
//! positions and origins of the coordinates and parameters alone, and frames
//! that are rotations.

use super::matrix3::determinant;
use super::{Entry, Lowerer};
use crate::graph::Id;
use crate::mechanics::RigidBody;
use crate::payload::BoxPayload;
use crate::spec::ast::Block;
use crate::value::{self, Matrix, Value};
use std::collections::HashMap;
use syn::Expr;
use syn::spanned::Spanned;

impl Lowerer {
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

    pub(super) fn gravity(&mut self) -> Vec<Id> {
        let zero = self.g.constant(0.0);
        self.gravity.clone().unwrap_or(vec![zero; 3])
    }

    pub(super) fn body(&mut self, b: &Block) {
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
        let owner = format!("body `{}`", b.name);
        let mass = f.get("mass").and_then(|e| self.positive(e, "mass"));
        let position = f
            .get("position")
            .and_then(|e| self.point(e, &format!("the position of {owner}")));
        let frame = match f.get("frame") {
            Some(e) => self.frame(e, &owner),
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

    /// A point `e` (`what`, e.g. "the position of body `tip`"): a 3-vector of
    /// the coordinates and parameters. One that depends on anything else is
    /// reported and still returned, so that later uses do not cascade.
    fn point(&mut self, e: &Expr, what: &str) -> Option<Vec<Id>> {
        let p = self.vector(e, 3)?;
        self.require_geometric(&p, e.span(), what);
        Some(p)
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
        let m3 = determinant(&a);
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

    pub(super) fn payload(&mut self, b: &Block) {
        let all = ["density", "origin", "frame", "x", "y", "z"];
        let f = self.fields(b, &all, &all);
        let owner = format!("payload `{}`", b.name);
        let density = f.get("density").and_then(|e| self.positive(e, "density"));
        let origin = f
            .get("origin")
            .and_then(|e| self.point(e, &format!("the origin of {owner}")));
        let frame = f.get("frame").and_then(|e| self.frame(e, &owner));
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
}
