//! Lowering spec expressions (`syn::Expr`) to [`Value`]s.
//!
//! Allowed forms: number literals; names (parameters, `let`s, `ex`/`ey`/`ez`,
//! `pi`); `theta[i]` and friends; `body.field`; `[a, b, c]`; unary `-`;
//! `+ - * /` with the usual scalar/vector/matrix rules; calls of
//! `rot_x rot_y rot_z diag dot cross transpose norm sin cos sqrt sqr powi`.
//! `abs` is only allowed as a term of a constraint (see `lower/constraint.rs`).

use super::lower::{Entry, Lowerer};
use crate::graph::Id;
use crate::value::{self, Axis, Matrix, Value};
use proc_macro2::Span;
use syn::spanned::Spanned;
use syn::{BinOp, Expr, Lit, UnOp};

impl Lowerer {
    /// The value of `e`, or `None` after recording why it has none.
    pub(super) fn eval(&mut self, e: &Expr) -> Option<Value> {
        match e {
            Expr::Lit(lit) => self
                .literal(&lit.lit)
                .map(|x| Value::Scalar(self.g.constant(x))),
            Expr::Paren(p) => self.eval(&p.expr),
            Expr::Group(p) => self.eval(&p.expr),
            Expr::Path(p) => match p.path.get_ident() {
                Some(id) => self.name(&id.to_string(), id.span()),
                None => self.fail(e.span(), "expected a name"),
            },
            Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => {
                let v = self.eval(&u.expr)?;
                Some(self.map(v, |g, x| g.neg(x)))
            }
            Expr::Binary(b) => self.binary(b),
            Expr::Index(ix) => self.index(ix),
            Expr::Field(f) => self.field(f),
            Expr::Array(a) => {
                let items: Option<Vec<Id>> = a.elems.iter().map(|x| self.scalar(x)).collect();
                Some(Value::Vector(items?))
            }
            Expr::Call(c) => self.call(c),
            Expr::MethodCall(m) => self.fail(
                m.span(),
                format!(
                    "method calls are not supported: write `{}(…)` instead",
                    m.method
                ),
            ),
            _ => self.fail(e.span(), "this kind of expression is not allowed in a spec"),
        }
    }

    /// The value of `e`, which must be a scalar.
    pub(super) fn scalar(&mut self, e: &Expr) -> Option<Id> {
        match self.eval(e)? {
            Value::Scalar(x) => Some(x),
            other => self.fail(
                e.span(),
                format!("expected a scalar, found {}", other.describe()),
            ),
        }
    }

    /// The value of `e`, which must be a vector of length `n`.
    pub(super) fn vector(&mut self, e: &Expr, n: usize) -> Option<Vec<Id>> {
        match self.eval(e)? {
            Value::Vector(v) if v.len() == n => Some(v),
            other => self.fail(
                e.span(),
                format!("expected a {n}-vector, found {}", other.describe()),
            ),
        }
    }

    /// The value of `e`, which must be a `n×n` matrix.
    pub(super) fn matrix(&mut self, e: &Expr, n: usize) -> Option<Matrix> {
        match self.eval(e)? {
            Value::Matrix(m) if m.rows == n && m.cols == n => Some(m),
            other => self.fail(
                e.span(),
                format!("expected a {n}×{n} matrix, found {}", other.describe()),
            ),
        }
    }

    pub(super) fn literal(&mut self, lit: &Lit) -> Option<f64> {
        let parsed = match lit {
            Lit::Float(f) => f.base10_parse::<f64>(),
            Lit::Int(i) => i.base10_parse::<f64>(),
            _ => return self.fail(lit.span(), "expected a number"),
        };
        match parsed {
            Ok(x) if x.is_finite() => Some(x),
            Ok(_) => self.fail(lit.span(), "this number is not finite"),
            Err(e) => self.fail(lit.span(), e.to_string()),
        }
    }

    fn name(&mut self, name: &str, span: Span) -> Option<Value> {
        match name {
            "ex" => return Some(Value::Vector(value::unit(&mut self.g, Axis::X))),
            "ey" => return Some(Value::Vector(value::unit(&mut self.g, Axis::Y))),
            "ez" => return Some(Value::Vector(value::unit(&mut self.g, Axis::Z))),
            "pi" => return Some(Value::Scalar(self.g.constant(std::f64::consts::PI))),
            _ => {}
        }
        match self.lookup(name) {
            Some(Entry::Value(v)) => Some(v.clone()),
            Some(Entry::Array { what, .. }) => {
                let what = *what;
                self.fail(span, format!("`{name}` is {what}: write `{name}[i]`"))
            }
            Some(Entry::Fields { what, .. }) => {
                let what = *what;
                self.fail(
                    span,
                    format!("`{name}` is {what}: use one of its fields, e.g. `{name}.position`"),
                )
            }
            None => self.fail(span, format!("unknown name `{name}`")),
        }
    }

    fn index(&mut self, ix: &syn::ExprIndex) -> Option<Value> {
        let i = match &*ix.index {
            Expr::Lit(syn::ExprLit {
                lit: Lit::Int(i), ..
            }) => i.base10_parse::<usize>().ok(),
            _ => None,
        };
        let Some(i) = i else {
            return self.fail(ix.index.span(), "an index must be an integer literal");
        };
        if let Expr::Path(p) = &*ix.expr
            && let Some(name) = p.path.get_ident()
            && let Some(Entry::Array { len, sym, .. }) = self.lookup(&name.to_string())
        {
            let (len, sym) = (*len, *sym);
            if i >= len {
                return self.fail(
                    ix.index.span(),
                    format!("index {i} is out of range: `{name}` has {len} entries"),
                );
            }
            return Some(Value::Scalar(self.g.var(sym(i as u32).var())));
        }
        match self.eval(&ix.expr)? {
            Value::Vector(v) if i < v.len() => Some(Value::Scalar(v[i])),
            Value::Vector(v) => self.fail(
                ix.index.span(),
                format!("index {i} is out of range for a {}-vector", v.len()),
            ),
            other => self.fail(ix.expr.span(), format!("cannot index {}", other.describe())),
        }
    }

    fn field(&mut self, f: &syn::ExprField) -> Option<Value> {
        let syn::Member::Named(member) = &f.member else {
            return self.fail(f.member.span(), "expected a field name");
        };
        let Expr::Path(p) = &*f.base else {
            return self.fail(f.base.span(), "expected a body or payload name");
        };
        let Some(base) = p.path.get_ident() else {
            return self.fail(f.base.span(), "expected a body or payload name");
        };
        match self.lookup(&base.to_string()) {
            Some(Entry::Fields { fields, .. }) => match fields.iter().find(|(n, _)| member == n) {
                Some((_, v)) => Some(v.clone()),
                None => {
                    let names: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
                    self.fail(
                        member.span(),
                        format!(
                            "`{base}` has no field `{member}` (it has: {})",
                            names.join(", ")
                        ),
                    )
                }
            },
            Some(_) => self.fail(base.span(), format!("`{base}` has no fields")),
            None => self.fail(base.span(), format!("unknown name `{base}`")),
        }
    }

    fn binary(&mut self, b: &syn::ExprBinary) -> Option<Value> {
        let (l, r) = (self.eval(&b.left), self.eval(&b.right));
        let (l, r) = (l?, r?);
        let g = &mut self.g;
        let out = match (&b.op, l, r) {
            (BinOp::Add(_) | BinOp::Sub(_), l, r) => {
                let sub = matches!(b.op, BinOp::Sub(_));
                match (l, r) {
                    (Value::Scalar(x), Value::Scalar(y)) => Ok(Value::Scalar(if sub {
                        g.difference(x, y)
                    } else {
                        g.sum(x, y)
                    })),
                    (Value::Vector(x), Value::Vector(y)) if x.len() == y.len() => {
                        Ok(Value::Vector(value::combine(g, &x, &y, sub)))
                    }
                    (Value::Matrix(x), Value::Matrix(y))
                        if (x.rows, x.cols) == (y.rows, y.cols) =>
                    {
                        let data = value::combine(g, &x.data, &y.data, sub);
                        Ok(Value::Matrix(Matrix::new(x.rows, x.cols, data)))
                    }
                    (l, r) => Err(format!(
                        "cannot add or subtract {} and {}",
                        l.describe(),
                        r.describe()
                    )),
                }
            }
            (BinOp::Mul(_), l, r) => match (l, r) {
                (Value::Scalar(x), Value::Scalar(y)) => Ok(Value::Scalar(g.prod(x, y))),
                (Value::Scalar(s), Value::Vector(v)) | (Value::Vector(v), Value::Scalar(s)) => {
                    Ok(Value::Vector(value::scale(g, s, &v)))
                }
                (Value::Scalar(s), Value::Matrix(m)) | (Value::Matrix(m), Value::Scalar(s)) => Ok(
                    Value::Matrix(Matrix::new(m.rows, m.cols, value::scale(g, s, &m.data))),
                ),
                (Value::Matrix(m), Value::Vector(v)) if m.cols == v.len() => {
                    Ok(Value::Vector(value::matvec(g, &m, &v)))
                }
                (Value::Matrix(a), Value::Matrix(c)) if a.cols == c.rows => {
                    Ok(Value::Matrix(value::matmul(g, &a, &c)))
                }
                (Value::Vector(_), Value::Vector(_)) => {
                    Err("cannot multiply two vectors: use `dot(a, b)` or `cross(a, b)`".into())
                }
                (l, r) => Err(format!(
                    "cannot multiply {} by {}",
                    l.describe(),
                    r.describe()
                )),
            },
            (BinOp::Div(_), l, Value::Scalar(d)) => Ok(match l {
                Value::Scalar(x) => Value::Scalar(g.quot(x, d)),
                Value::Vector(v) => Value::Vector(v.iter().map(|&x| g.quot(x, d)).collect()),
                Value::Matrix(m) => {
                    let data = m.data.iter().map(|&x| g.quot(x, d)).collect();
                    Value::Matrix(Matrix::new(m.rows, m.cols, data))
                }
            }),
            (BinOp::Div(_), _, r) => Err(format!("cannot divide by {}", r.describe())),
            (BinOp::Le(_), ..) => Err("`<=` is only allowed at the top of a constraint".into()),
            _ => Err("only `+`, `-`, `*` and `/` are allowed".into()),
        };
        out.map_or_else(|msg| self.fail(b.span(), msg), Some)
    }

    fn call(&mut self, c: &syn::ExprCall) -> Option<Value> {
        let Expr::Path(p) = &*c.func else {
            return self.fail(c.func.span(), "expected a function name");
        };
        let Some(fname) = p.path.get_ident().map(|i| i.to_string()) else {
            return self.fail(c.func.span(), "expected a function name");
        };
        let args: Vec<&Expr> = c.args.iter().collect();
        let arity = |n: usize| -> Result<(), String> {
            (args.len() == n)
                .then_some(())
                .ok_or_else(|| format!("`{fname}` takes {n} argument(s), found {}", args.len()))
        };
        let check = match fname.as_str() {
            "rot_x" | "rot_y" | "rot_z" | "transpose" | "norm" | "sin" | "cos" | "sqrt" | "sqr" => {
                arity(1)
            }
            "dot" | "cross" | "powi" => arity(2),
            "diag" => (!args.is_empty())
                .then_some(())
                .ok_or_else(|| "`diag` needs entries".into()),
            "abs" => Err("`abs` is only allowed as a term of a constraint, e.g. \
                          `constraint c = abs(a) + abs(b) <= bound;`"
                .into()),
            _ => Err(format!("unknown function `{fname}`")),
        };
        if let Err(msg) = check {
            return self.fail(c.span(), msg);
        }
        let out = match fname.as_str() {
            "rot_x" | "rot_y" | "rot_z" => {
                let axis = match fname.as_str() {
                    "rot_x" => Axis::X,
                    "rot_y" => Axis::Y,
                    _ => Axis::Z,
                };
                let angle = self.scalar(args[0])?;
                Value::Matrix(value::rotation(&mut self.g, axis, angle))
            }
            "diag" => {
                let d: Option<Vec<Id>> = args.iter().map(|a| self.scalar(a)).collect();
                Value::Matrix(value::diag(&mut self.g, &d?))
            }
            "dot" | "cross" => {
                let (a, b) = (self.eval(args[0])?, self.eval(args[1])?);
                match (a, b) {
                    (Value::Vector(a), Value::Vector(b))
                        if a.len() == b.len() && fname == "dot" =>
                    {
                        Value::Scalar(value::dot(&mut self.g, &a, &b))
                    }
                    (Value::Vector(a), Value::Vector(b)) if a.len() == 3 && b.len() == 3 => {
                        Value::Vector(value::cross(&mut self.g, &a, &b))
                    }
                    (a, b) => {
                        let need = if fname == "dot" {
                            "two vectors of equal length"
                        } else {
                            "two 3-vectors"
                        };
                        return self.fail(
                            c.span(),
                            format!(
                                "`{fname}` needs {need}, found {} and {}",
                                a.describe(),
                                b.describe()
                            ),
                        );
                    }
                }
            }
            "transpose" => match self.eval(args[0])? {
                Value::Matrix(m) => Value::Matrix(value::transpose(&mut self.g, &m)),
                other => {
                    return self.fail(
                        args[0].span(),
                        format!("cannot transpose {}", other.describe()),
                    );
                }
            },
            "norm" => match self.eval(args[0])? {
                Value::Vector(v) => {
                    let d = value::dot(&mut self.g, &v, &v);
                    Value::Scalar(self.g.sqrt(d))
                }
                other => {
                    return self.fail(
                        args[0].span(),
                        format!("`norm` needs a vector, found {}", other.describe()),
                    );
                }
            },
            "powi" => {
                let x = self.scalar(args[0])?;
                let n = match args[1] {
                    Expr::Lit(syn::ExprLit {
                        lit: Lit::Int(i), ..
                    }) => i.base10_parse::<i32>().ok(),
                    Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => match &*u.expr {
                        Expr::Lit(syn::ExprLit {
                            lit: Lit::Int(i), ..
                        }) => i.base10_parse::<i32>().ok().map(|n| -n),
                        _ => None,
                    },
                    _ => None,
                };
                let Some(n) = n else {
                    return self.fail(
                        args[1].span(),
                        "the exponent of `powi` must be an integer literal",
                    );
                };
                Value::Scalar(self.g.powi(x, n))
            }
            _ => {
                let x = self.scalar(args[0])?;
                let g = &mut self.g;
                Value::Scalar(match fname.as_str() {
                    "sin" => g.sin(x),
                    "cos" => g.cos(x),
                    "sqrt" => g.sqrt(x),
                    _ => g.powi(x, 2),
                })
            }
        };
        Some(out)
    }

    fn map(&mut self, v: Value, mut f: impl FnMut(&mut crate::graph::Graph, Id) -> Id) -> Value {
        let g = &mut self.g;
        match v {
            Value::Scalar(x) => Value::Scalar(f(g, x)),
            Value::Vector(xs) => Value::Vector(xs.into_iter().map(|x| f(g, x)).collect()),
            Value::Matrix(m) => {
                let data = m.data.iter().map(|&x| f(g, x)).collect();
                Value::Matrix(Matrix::new(m.rows, m.cols, data))
            }
        }
    }
}
