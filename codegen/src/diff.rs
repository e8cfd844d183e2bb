//! Symbolic differentiation on the DAG (forward mode).
//!
//! One sweep over the nodes reachable from the roots computes `∂n/∂v` for
//! every node `n` at once, reusing shared subexpressions (`d(a/b) = (da − q·db)/b`
//! with `q = a/b` the node itself, `d√a = da / (2√a)` with `√a` the node
//! itself), so derivative graphs stay proportional to the original one. A
//! Jacobian costs one sweep per variable; the Hessians of several functions
//! cost one sweep per variable over their gradients.

use crate::graph::{Graph, Id, Node};

/// `∂root/∂Var(v)` for each root.
pub fn derivative(g: &mut Graph, roots: &[Id], v: u32) -> Vec<Id> {
    let mark = g.reachable(roots);
    let mut d: Vec<Option<Id>> = vec![None; mark.len()];
    let zero = g.constant(0.0);
    for i in 0..mark.len() {
        if !mark[i] {
            continue;
        }
        let node = g.nodes()[i];
        let id = Id::from_usize(i);
        let dc = |c: Id| d[c.index()].expect("child differentiated first");
        let di = match node {
            Node::Const(_) => zero,
            Node::Var(u) => g.constant(if u == v { 1.0 } else { 0.0 }),
            Node::Add(a, b) => g.sum(dc(a), dc(b)),
            Node::Sub(a, b) => g.difference(dc(a), dc(b)),
            Node::Mul(a, b) => {
                let (da, db) = (dc(a), dc(b));
                let l = g.prod(da, b);
                let r = g.prod(a, db);
                g.sum(l, r)
            }
            Node::Div(a, b) => {
                let (da, db) = (dc(a), dc(b));
                let qdb = g.prod(id, db);
                let num = g.difference(da, qdb);
                g.quot(num, b)
            }
            Node::Neg(a) => g.neg(dc(a)),
            Node::Powi(a, n) => {
                let da = dc(a);
                let p = g.powi(a, n - 1);
                let c = g.constant(f64::from(n));
                let cp = g.prod(c, p);
                g.prod(cp, da)
            }
            Node::Sqrt(a) => {
                let da = dc(a);
                let two = g.constant(2.0);
                let den = g.prod(two, id);
                g.quot(da, den)
            }
            Node::Sin(a) => {
                let da = dc(a);
                let c = g.cos(a);
                g.prod(c, da)
            }
            Node::Cos(a) => {
                let da = dc(a);
                let s = g.sin(a);
                let p = g.prod(s, da);
                g.neg(p)
            }
            // d|a| = sign(a) da = (a / |a|) da, valid wherever a ≠ 0.
            Node::Abs(a) => {
                let da = dc(a);
                let sign = g.quot(a, id);
                g.prod(sign, da)
            }
        };
        d[i] = Some(di);
    }
    roots
        .iter()
        .map(|r| d[r.index()].expect("root differentiated"))
        .collect()
}

/// Jacobian `J[i][j] = ∂fᵢ/∂Var(vars[j])`, row-major.
pub fn jacobian(g: &mut Graph, f: &[Id], vars: &[u32]) -> Vec<Id> {
    let mut jac = vec![Id::from_usize(0); f.len() * vars.len()];
    for (j, &v) in vars.iter().enumerate() {
        for (i, dfi) in derivative(g, f, v).into_iter().enumerate() {
            jac[i * vars.len() + j] = dfi;
        }
    }
    jac
}

/// Gradient `∇f` with respect to `vars`.
pub fn gradient(g: &mut Graph, f: Id, vars: &[u32]) -> Vec<Id> {
    jacobian(g, &[f], vars)
}

/// Hessians `Hₖ[i][j] = ∂²fₖ/∂xᵢ∂xⱼ` of every `fₖ`, each a full symmetric
/// row-major `n × n` block (`n = vars.len()`), blocks concatenated.
///
/// Only the lower triangle is differentiated (`∂(∂fₖ/∂xᵢ)/∂xⱼ` for `i ≥ j`);
/// the upper one is the same node.
pub fn hessians(g: &mut Graph, f: &[Id], vars: &[u32]) -> Vec<Id> {
    let n = vars.len();
    let grads: Vec<Vec<Id>> = f.iter().map(|&fk| gradient(g, fk, vars)).collect();
    let mut out = vec![Id::from_usize(0); f.len() * n * n];
    for (j, &v) in vars.iter().enumerate() {
        let roots: Vec<Id> = grads
            .iter()
            .flat_map(|gk| gk[j..].iter().copied())
            .collect();
        let cols = derivative(g, &roots, v);
        for (k, chunk) in cols.chunks(n - j).enumerate() {
            for (off, &h) in chunk.iter().enumerate() {
                let i = j + off;
                out[k * n * n + i * n + j] = h;
                out[k * n * n + j * n + i] = h;
            }
        }
    }
    out
}
