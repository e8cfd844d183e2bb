//! The hash-consed expression DAG.
//!
//! Expressions live in one flat [`Graph`]: a `Vec` of [`Node`]s addressed by
//! [`Id`]. **Invariant: a node's children have smaller ids than the node**, so
//! the node list is a topological order and every pass (evaluation,
//! differentiation, lowering to a tape) is a single forward sweep. Structurally
//! equal nodes are stored once (a memo map in [`Graph::add`]), which makes
//! common-subexpression elimination a by-product of construction.
//!
//! The smart constructors ([`Graph::add_op`] and friends) fold constants and
//! apply a few algebraic identities (`x + 0 = x`, `x · 1 = x`, `x − x = 0`,
//! `−(−x) = x`, canonical operand order of `+` and `·`, …). Folding is done
//! **only when the floating-point result is exact**, so that interval
//! evaluation of the graph stays a rigorous enclosure of the real-number
//! expression the user wrote.

use std::collections::HashMap;

/// Index of a node in a [`Graph`] (or a slot of a [`Tape`](crate::Tape)).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(u32);

impl Id {
    /// The position of the node in its graph.
    pub fn index(self) -> usize {
        self.0 as usize
    }
    pub(crate) fn from_usize(i: usize) -> Self {
        Id(u32::try_from(i).expect("expression graph exceeds u32::MAX nodes"))
    }
}

/// One operation. Children are [`Id`]s of earlier nodes.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as `f64` bits (`-0.0` is normalised to `0.0`).
    Const(u64),
    /// An input variable (its meaning is up to the owner of the graph).
    Var(u32),
    /// `a + b`.
    Add(Id, Id),
    /// `a − b`.
    Sub(Id, Id),
    /// `a · b`.
    Mul(Id, Id),
    /// `a / b`.
    Div(Id, Id),
    /// `−a`.
    Neg(Id),
    /// `aⁿ`.
    Powi(Id, i32),
    /// `√a`.
    Sqrt(Id),
    /// `sin a`.
    Sin(Id),
    /// `cos a`.
    Cos(Id),
    /// `|a|`.
    Abs(Id),
}

impl Node {
    /// The constant's value, if this is a constant.
    pub fn as_const(self) -> Option<f64> {
        match self {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The children of this node, in order.
    pub fn children(self) -> impl Iterator<Item = Id> {
        let (a, b) = match self {
            Node::Const(_) | Node::Var(_) => (None, None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => {
                (Some(a), Some(b))
            }
            Node::Neg(a)
            | Node::Powi(a, _)
            | Node::Sqrt(a)
            | Node::Sin(a)
            | Node::Cos(a)
            | Node::Abs(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }

    /// The same operation on other children (`f` maps each child).
    pub fn map_children(self, mut f: impl FnMut(Id) -> Id) -> Node {
        match self {
            Node::Const(_) | Node::Var(_) => self,
            Node::Add(a, b) => Node::Add(f(a), f(b)),
            Node::Sub(a, b) => Node::Sub(f(a), f(b)),
            Node::Mul(a, b) => Node::Mul(f(a), f(b)),
            Node::Div(a, b) => Node::Div(f(a), f(b)),
            Node::Neg(a) => Node::Neg(f(a)),
            Node::Powi(a, n) => Node::Powi(f(a), n),
            Node::Sqrt(a) => Node::Sqrt(f(a)),
            Node::Sin(a) => Node::Sin(f(a)),
            Node::Cos(a) => Node::Cos(f(a)),
            Node::Abs(a) => Node::Abs(f(a)),
        }
    }
}

/// A hash-consed expression DAG with simplifying constructors.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    /// All nodes, children before parents.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Stores `node` as it is (no simplification) and returns its id; an
    /// equal node already stored is returned instead.
    pub fn add(&mut self, node: Node) -> Id {
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let id = Id::from_usize(self.nodes.len());
        debug_assert!(
            node.children().all(|c| c < id),
            "children must precede parents"
        );
        self.nodes.push(node);
        self.memo.insert(node, id);
        id
    }

    /// The constant `x`.
    pub fn constant(&mut self, x: f64) -> Id {
        let x = if x == 0.0 { 0.0 } else { x };
        self.add(Node::Const(x.to_bits()))
    }

    /// The variable `v`.
    pub fn var(&mut self, v: u32) -> Id {
        self.add(Node::Var(v))
    }

    /// The constant value of `id`, if it is a constant.
    pub fn const_value(&self, id: Id) -> Option<f64> {
        self.node(id).as_const()
    }

    fn is_const(&self, id: Id, x: f64) -> bool {
        self.const_value(id) == Some(x)
    }

    /// Re-creates `node` through the simplifying constructors (children are
    /// taken as they are).
    pub fn add_op(&mut self, node: Node) -> Id {
        match node {
            Node::Const(_) | Node::Var(_) => self.add(node),
            Node::Add(a, b) => self.sum(a, b),
            Node::Sub(a, b) => self.difference(a, b),
            Node::Mul(a, b) => self.prod(a, b),
            Node::Div(a, b) => self.quot(a, b),
            Node::Neg(a) => self.neg(a),
            Node::Powi(a, n) => self.powi(a, n),
            Node::Sqrt(a) => self.sqrt(a),
            Node::Sin(a) => self.sin(a),
            Node::Cos(a) => self.cos(a),
            Node::Abs(a) => self.abs(a),
        }
    }

    /// Commutative operands in canonical order: constants first, then by id.
    fn ordered(&self, a: Id, b: Id) -> (Id, Id) {
        match (self.const_value(a).is_some(), self.const_value(b).is_some()) {
            (false, true) => (b, a),
            (true, false) => (a, b),
            _ => (a.min(b), a.max(b)),
        }
    }

    /// `a + b`.
    pub fn sum(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b))
            && let Some(z) = exact::sum(x, y)
        {
            return self.constant(z);
        }
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if let Node::Neg(y) = self.node(b) {
            return self.difference(a, y);
        }
        if let Node::Neg(x) = self.node(a) {
            return self.difference(b, x);
        }
        if a == b {
            let two = self.constant(2.0);
            return self.prod(two, a);
        }
        let (a, b) = self.ordered(a, b);
        self.add(Node::Add(a, b))
    }

    /// `a − b`.
    pub fn difference(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b))
            && let Some(z) = exact::sum(x, -y)
        {
            return self.constant(z);
        }
        if a == b {
            return self.constant(0.0);
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return self.neg(b);
        }
        if let Node::Neg(y) = self.node(b) {
            return self.sum(a, y);
        }
        self.add(Node::Sub(a, b))
    }

    /// `a · b`.
    pub fn prod(&mut self, a: Id, b: Id) -> Id {
        let (a, b) = self.ordered(a, b);
        if let Some(x) = self.const_value(a) {
            if let Some(y) = self.const_value(b)
                && let Some(z) = exact::prod(x, y)
            {
                return self.constant(z);
            }
            if x == 0.0 {
                return a;
            }
            if x == 1.0 {
                return b;
            }
            if x == -1.0 {
                return self.neg(b);
            }
            // c₁ · (c₂ · y) = (c₁c₂) · y when c₁c₂ is exact.
            if let Node::Mul(c, y) = self.node(b)
                && let Some(z) = self.const_value(c).and_then(|c| exact::prod(x, c))
            {
                let z = self.constant(z);
                return self.prod(z, y);
            }
        }
        if let Node::Neg(x) = self.node(a) {
            let p = self.prod(x, b);
            return self.neg(p);
        }
        if let Node::Neg(y) = self.node(b) {
            let p = self.prod(a, y);
            return self.neg(p);
        }
        if a == b {
            return self.powi(a, 2);
        }
        self.add(Node::Mul(a, b))
    }

    /// `a / b`.
    pub fn quot(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b))
            && let Some(z) = exact::quot(x, y)
        {
            return self.constant(z);
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(a, 0.0) && !self.is_const(b, 0.0) {
            return a;
        }
        if a == b {
            return self.constant(1.0);
        }
        if let Node::Neg(x) = self.node(a) {
            let q = self.quot(x, b);
            return self.neg(q);
        }
        self.add(Node::Div(a, b))
    }

    /// `−a`.
    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(bits) => self.constant(-f64::from_bits(bits)),
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.difference(y, x),
            _ => self.add(Node::Neg(a)),
        }
    }

    /// `aⁿ`.
    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        match n {
            0 => return self.constant(1.0),
            1 => return a,
            _ => {}
        }
        if let Some(z) = self.const_value(a).and_then(|x| exact::powi(x, n)) {
            return self.constant(z);
        }
        match self.node(a) {
            Node::Powi(x, m) if m.checked_mul(n).is_some() && (m > 0) == (n > 0) => {
                self.powi(x, m * n)
            }
            Node::Neg(x) if n % 2 == 0 => self.powi(x, n),
            _ => self.add(Node::Powi(a, n)),
        }
    }

    /// `√a`.
    pub fn sqrt(&mut self, a: Id) -> Id {
        if let Some(z) = self.const_value(a).and_then(exact::sqrt) {
            return self.constant(z);
        }
        self.add(Node::Sqrt(a))
    }

    /// `sin a`.
    pub fn sin(&mut self, a: Id) -> Id {
        if self.is_const(a, 0.0) {
            return a;
        }
        if let Node::Neg(x) = self.node(a) {
            let s = self.sin(x);
            return self.neg(s);
        }
        self.add(Node::Sin(a))
    }

    /// `cos a`.
    pub fn cos(&mut self, a: Id) -> Id {
        if self.is_const(a, 0.0) {
            return self.constant(1.0);
        }
        if let Node::Neg(x) = self.node(a) {
            return self.cos(x);
        }
        self.add(Node::Cos(a))
    }

    /// `|a|`.
    pub fn abs(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(bits) => self.constant(f64::from_bits(bits).abs()),
            Node::Neg(x) => self.abs(x),
            Node::Abs(_) => a,
            _ => self.add(Node::Abs(a)),
        }
    }

    /// `Σ terms` (0 for none).
    pub fn sum_all(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let zero = self.constant(0.0);
        terms.into_iter().fold(zero, |acc, t| self.sum(acc, t))
    }

    /// Marks every node reachable from `roots` (`true` at its index).
    pub fn reachable(&self, roots: &[Id]) -> Vec<bool> {
        let mut mark = vec![false; self.nodes.len()];
        for r in roots {
            mark[r.index()] = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if mark[i] {
                for c in self.nodes[i].children() {
                    mark[c.index()] = true;
                }
            }
        }
        mark
    }

    /// Replaces variables by expressions: `subst(v)` gives the replacement of
    /// `Var(v)` (or `None` to keep it). Returns the images of `roots`.
    pub fn substitute(&mut self, roots: &[Id], subst: impl Fn(u32) -> Option<Id>) -> Vec<Id> {
        let mark = self.reachable(roots);
        let mut image: Vec<Option<Id>> = vec![None; mark.len()];
        for i in 0..mark.len() {
            if !mark[i] {
                continue;
            }
            let node = self.nodes[i];
            image[i] = Some(match node {
                Node::Var(v) => subst(v).unwrap_or(Id::from_usize(i)),
                _ => {
                    let mapped = node.map_children(|c| image[c.index()].expect("child mapped"));
                    self.add_op(mapped)
                }
            });
        }
        roots
            .iter()
            .map(|r| image[r.index()].expect("root mapped"))
            .collect()
    }
}

/// Constant folding that only accepts results the `f64` operation computes
/// exactly (checked with error-free transformations), so folded constants
/// never introduce rounding that an interval evaluation could not see.
mod exact {
    pub fn sum(x: f64, y: f64) -> Option<f64> {
        let s = x + y;
        // TwoSum: the rounding error of x + y is exactly this.
        let bp = s - x;
        let err = (x - (s - bp)) + (y - bp);
        (s.is_finite() && err == 0.0).then_some(s)
    }

    pub fn prod(x: f64, y: f64) -> Option<f64> {
        let p = x * y;
        (p.is_finite() && x.mul_add(y, -p) == 0.0).then_some(p)
    }

    pub fn quot(x: f64, y: f64) -> Option<f64> {
        let q = x / y;
        (q.is_finite() && y != 0.0 && q.mul_add(y, -x) == 0.0).then_some(q)
    }

    pub fn powi(x: f64, n: i32) -> Option<f64> {
        let mut acc = 1.0;
        for _ in 0..n.unsigned_abs() {
            acc = prod(acc, x)?;
        }
        if n < 0 { quot(1.0, acc) } else { Some(acc) }
    }

    pub fn sqrt(x: f64) -> Option<f64> {
        let r = x.sqrt();
        (r.is_finite() && r.mul_add(r, -x) == 0.0).then_some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_equal_nodes() {
        let mut g = Graph::new();
        let x = g.var(0);
        let y = g.var(1);
        let a = g.prod(x, y);
        let b = g.prod(y, x);
        assert_eq!(a, b);
        assert_eq!(g.len(), 3);
    }

    #[test]
    fn identities_simplify() {
        let mut g = Graph::new();
        let x = g.var(0);
        let zero = g.constant(0.0);
        let one = g.constant(1.0);
        assert_eq!(g.sum(x, zero), x);
        assert_eq!(g.prod(one, x), x);
        assert_eq!(g.difference(x, x), zero);
        let nx = g.neg(x);
        assert_eq!(g.neg(nx), x);
        let sq = g.powi(x, 2);
        assert_eq!(g.prod(nx, nx), sq);
    }

    #[test]
    fn folds_only_exact_constants() {
        let mut g = Graph::new();
        let one = g.constant(1.0);
        let three = g.constant(3.0);
        let half = g.constant(0.5);
        let q = g.quot(one, three);
        assert!(
            g.const_value(q).is_none(),
            "1/3 is inexact and must stay a division"
        );
        let two = g.quot(one, half);
        assert_eq!(g.const_value(two), Some(2.0));
        let tenth = g.constant(0.1);
        let fifth = g.constant(0.2);
        let s = g.sum(tenth, fifth);
        assert!(g.const_value(s).is_none(), "0.1 + 0.2 is inexact");
    }
}
