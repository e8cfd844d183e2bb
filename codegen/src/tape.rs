//! A flat instruction list ("tape") for one function, and its interpreter.
//!
//! A [`Tape`] is the part of a [`Graph`] reachable from a function's outputs,
//! renumbered densely (slot `i` holds node `i`, children first) with each
//! `Var` replaced by the position of its input. The same tape is interpreted
//! here and emitted as Rust by [`emit`](crate::emit), so comparing the two
//! catches code-generation bugs.

use crate::graph::{Graph, Id, Node};
use vitrum_scalar::Scalar;

/// A straight-line program: `slots[i] = nodes[i](slots[children])`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    nodes: Vec<Node>,
    outputs: Vec<Id>,
    n_inputs: usize,
}

impl Tape {
    /// Lowers `outputs` of `g`; `inputs[k]` is the variable read as input `k`.
    ///
    /// Panics if an output depends on a variable not listed in `inputs`
    /// (a bug in the caller, not in user input).
    #[track_caller]
    pub fn new(g: &Graph, outputs: &[Id], inputs: &[u32]) -> Tape {
        let mark = g.reachable(outputs);
        let mut slot = vec![None; g.len()];
        let mut nodes = Vec::new();
        for (i, &node) in g.nodes().iter().enumerate() {
            if !mark[i] {
                continue;
            }
            let lowered = match node {
                Node::Var(v) => {
                    let k = inputs
                        .iter()
                        .position(|&u| u == v)
                        .unwrap_or_else(|| panic!("variable {v} is not an input of this tape"));
                    Node::Var(k as u32)
                }
                _ => node.map_children(|c| slot[c.index()].expect("child lowered first")),
            };
            slot[i] = Some(Id::from_usize(nodes.len()));
            nodes.push(lowered);
        }
        let outputs = outputs
            .iter()
            .map(|o| slot[o.index()].expect("output lowered"))
            .collect();
        Tape {
            nodes,
            outputs,
            n_inputs: inputs.len(),
        }
    }

    /// The instructions, children first; `Var(k)` reads input `k`.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The slot of each output.
    pub fn outputs(&self) -> &[Id] {
        &self.outputs
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of arithmetic instructions (constants and inputs not counted).
    pub fn n_ops(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| !matches!(n, Node::Const(_) | Node::Var(_)))
            .count()
    }

    /// Evaluates the tape; `work` is scratch space, resized as needed (pass the
    /// same one to every call so that repeated evaluation does not allocate).
    #[track_caller]
    pub fn eval<S: Scalar>(&self, inputs: &[S], outputs: &mut [S], work: &mut Vec<S>) {
        assert_eq!(inputs.len(), self.n_inputs, "wrong number of tape inputs");
        assert_eq!(
            outputs.len(),
            self.outputs.len(),
            "wrong number of tape outputs"
        );
        work.clear();
        for &node in &self.nodes {
            let x = |id: Id| work[id.index()];
            let value = match node {
                Node::Const(bits) => S::from_f64(f64::from_bits(bits)),
                Node::Var(k) => inputs[k as usize],
                Node::Add(a, b) => x(a) + x(b),
                Node::Sub(a, b) => x(a) - x(b),
                Node::Mul(a, b) => x(a) * x(b),
                Node::Div(a, b) => x(a) / x(b),
                Node::Neg(a) => -x(a),
                Node::Powi(a, 2) => x(a).sqr(),
                Node::Powi(a, n) => x(a).powi(n),
                Node::Sqrt(a) => x(a).sqrt(),
                Node::Sin(a) => x(a).sin(),
                Node::Cos(a) => x(a).cos(),
                Node::Abs(a) => x(a).abs(),
            };
            work.push(value);
        }
        for (o, id) in outputs.iter_mut().zip(&self.outputs) {
            *o = work[id.index()];
        }
    }

    /// Evaluates on `f64`, allocating (convenience for tools and tests).
    pub fn eval_f64(&self, inputs: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.outputs.len()];
        self.eval(inputs, &mut out, &mut Vec::with_capacity(self.nodes.len()));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diff;

    #[test]
    fn interprets_a_small_function_and_its_derivative() {
        let mut g = Graph::new();
        let x = g.var(7);
        let y = g.var(3);
        // f = sin(x) · y² / (1 + x²)
        let s = g.sin(x);
        let y2 = g.powi(y, 2);
        let num = g.prod(s, y2);
        let one = g.constant(1.0);
        let x2 = g.powi(x, 2);
        let den = g.sum(one, x2);
        let f = g.quot(num, den);
        let df = diff::gradient(&mut g, f, &[7, 3]);
        let tape = Tape::new(&g, &[f, df[0], df[1]], &[7, 3]);
        let (xv, yv) = (0.7_f64, -1.3_f64);
        let out = tape.eval_f64(&[xv, yv]);
        let fx = |x: f64, y: f64| x.sin() * y * y / (1.0 + x * x);
        assert!((out[0] - fx(xv, yv)).abs() < 1e-15);
        let h = 1e-6;
        let fdx = (fx(xv + h, yv) - fx(xv - h, yv)) / (2.0 * h);
        let fdy = (fx(xv, yv + h) - fx(xv, yv - h)) / (2.0 * h);
        assert!((out[1] - fdx).abs() < 1e-8, "{} vs {fdx}", out[1]);
        assert!((out[2] - fdy).abs() < 1e-8, "{} vs {fdy}", out[2]);
    }
}
