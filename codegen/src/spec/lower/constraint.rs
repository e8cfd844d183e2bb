//! Constraints `name: lhs <= bound`: the left side split into a smooth part
//! and a sum of weighted `abs` terms, lowered to its 2ᴷ smooth pieces.

use super::Lowerer;
use crate::graph::Id;
use crate::model::{Constraint, Piece};
use crate::spec::ast;
use syn::spanned::Spanned;
use syn::{BinOp, Expr};

impl Lowerer {
    pub(super) fn constraint(&mut self, c: &ast::Constraint) {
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
        // With a smooth part free of states, the pieces of complementary
        // signs differ by a constant and a sign.
        let constant_smooth = self
            .foreign_symbol(&[smooth], super::dependence::is_parameter)
            .is_none();
        let g = &mut self.g;
        let all_signs = (1usize << terms.len()) - 1;
        let pieces = (0..1usize << terms.len())
            .map(|signs| {
                let mut v = g.difference(smooth, bound);
                let mut label = String::new();
                for (k, &(w, a)) in terms.iter().enumerate() {
                    let wa = g.prod(w, a);
                    let negative = signs >> (terms.len() - 1 - k) & 1 == 1;
                    v = if negative {
                        g.difference(v, wa)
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
                let complement = all_signs ^ signs;
                let negation = (constant_smooth && complement < signs).then_some(complement);
                Piece {
                    name,
                    value: v,
                    negation,
                }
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
