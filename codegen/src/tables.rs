//! A model's tables: its sizes and names, which the runtime's `Model`
//! reads beside the functions. One derivation for both the emitted Rust
//! ([`emit`](crate::emit)) and a model read at run time.

use crate::functions::ModelFunctions;
use crate::model::{Dynamics, SymbolicModel};

/// A model's sizes and names (see the runtime's `Model` trait, method by method).
#[derive(Clone, Debug, PartialEq)]
pub struct Tables {
    /// The spec's model name.
    pub name: String,
    /// Inputs u (and controls v = u̇).
    pub nq: usize,
    /// States.
    pub ns: usize,
    /// Disturbances.
    pub nw: usize,
    /// Derived from bodies (not explicit dynamics).
    pub mechanical: bool,
    /// Rows of f with a nonzero Hessian.
    pub hessian_rows: Vec<usize>,
    /// The smooth constraint pieces.
    pub pieces: Vec<String>,
    /// The constraints as written.
    pub measures: Vec<String>,
    /// Each piece's constraint (an index into `measures`).
    pub piece_measures: Vec<usize>,
    /// Each piece's earlier negated twin, if any.
    pub piece_negations: Vec<Option<usize>>,
    /// The payloads.
    pub payloads: Vec<String>,
    /// Points of the `points` function.
    pub n_points: usize,
    /// Every function's name and output length, in `ModelFunctions` order.
    pub functions: Vec<(String, usize)>,
    /// Every parameter's name and default, in spec order.
    pub params: Vec<(String, f64)>,
}

impl Tables {
    /// The tables of `model` and its functions.
    pub fn new(model: &SymbolicModel, fns: &ModelFunctions) -> Tables {
        let mut piece_negations = Vec::new();
        let mut first = 0;
        for c in &model.constraints {
            piece_negations.extend(c.pieces.iter().map(|p| p.negation.map(|k| first + k)));
            first += c.pieces.len();
        }
        Tables {
            name: model.name.clone(),
            nq: model.nq(),
            ns: model.ns(),
            nw: model.nw(),
            mechanical: model.dynamics == Dynamics::Mechanical,
            hessian_rows: fns.hessian_rows.clone(),
            pieces: model.pieces().map(|p| p.name.clone()).collect(),
            measures: model.constraints.iter().map(|c| c.name.clone()).collect(),
            piece_measures: (model.constraints.iter().enumerate())
                .flat_map(|(i, c)| c.pieces.iter().map(move |_| i))
                .collect(),
            piece_negations,
            payloads: model.payloads.iter().map(|p| p.name.clone()).collect(),
            n_points: model.points.len() / 3,
            functions: (fns.functions.iter())
                .map(|f| (f.name.to_string(), f.n_out()))
                .collect(),
            params: (model.params.iter())
                .map(|p| (p.name.clone(), p.default))
                .collect(),
        }
    }
}
