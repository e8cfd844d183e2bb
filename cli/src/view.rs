//! One view of a model for the CLI: a compiled built-in (generated code) or a
//! spec file (tape interpreter, no recompilation). Both expose the same
//! functions by name, so `eval` is written once.

use std::path::Path;
use vitrum::Model;
use vitrum_codegen::Compiled;
use vitrum_models::WithModel;

/// A model the CLI can evaluate.
pub enum ModelView {
    /// A built-in model, compiled into this binary.
    BuiltIn(Box<dyn Evaluate>),
    /// A spec file, interpreted.
    Spec(Box<Compiled>),
}

/// A compiled model's sizes, names and functions by name: what `eval` needs
/// of any [`Model`], as an object.
pub trait Evaluate {
    /// `(NS, NW, NQ)`.
    fn dims(&self) -> (usize, usize, usize);
    /// Names of the smooth constraint pieces, the constraints and the payloads.
    fn names(&self) -> [Vec<String>; 3];
    /// Evaluates the function called `name` at `(s, w)`.
    fn call(&self, name: &str, s: &[f64], w: &[f64]) -> Vec<f64>;
}

impl<M: Model> Evaluate for M {
    fn dims(&self) -> (usize, usize, usize) {
        (M::NS, M::NW, M::NQ)
    }

    fn names(&self) -> [Vec<String>; 3] {
        let own = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        [own(M::CONSTRAINTS), own(M::MEASURES), own(M::PAYLOADS)]
    }

    fn call(&self, name: &str, s: &[f64], w: &[f64]) -> Vec<f64> {
        call_compiled(self, name, s, w)
    }
}

/// The registry's visitor that boxes the model it is given.
struct Boxed;

impl WithModel for Boxed {
    type Output = Box<dyn Evaluate>;
    fn run<M: Model + Clone + 'static>(self, model: M) -> Box<dyn Evaluate> {
        Box::new(model)
    }
}

/// Reads and compiles a spec file; errors are rendered with file:line:col.
pub fn compile_file(path: &Path) -> Result<Compiled, String> {
    let source = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the spec file `{}`: {e}", path.display()))?;
    let compiled = vitrum_codegen::compile_str(&source)
        .map_err(|d| d.render(&source, &path.display().to_string()))?;
    Ok(compiled)
}

impl ModelView {
    /// A built-in model by name.
    pub fn built_in(name: &str) -> Result<Self, String> {
        vitrum_models::with_model(name, Boxed)
            .map(ModelView::BuiltIn)
            .map_err(|unknown| unknown.to_string())
    }

    /// `(NS, NW, NQ)`.
    pub fn dims(&self) -> (usize, usize, usize) {
        match self {
            ModelView::BuiltIn(m) => m.dims(),
            ModelView::Spec(c) => (c.model.ns(), c.model.nw(), c.model.nq()),
        }
    }

    /// Names of the smooth constraint pieces, the constraints and the payloads.
    pub fn names(&self) -> [Vec<String>; 3] {
        match self {
            ModelView::BuiltIn(m) => m.names(),
            ModelView::Spec(c) => [
                c.model.pieces().map(|p| p.name.clone()).collect(),
                c.model.constraints.iter().map(|c| c.name.clone()).collect(),
                c.model.payloads.iter().map(|p| p.name.clone()).collect(),
            ],
        }
    }

    /// Evaluates the function called `name` at `(s, w)`.
    pub fn call(&self, name: &str, s: &[f64], w: &[f64]) -> Vec<f64> {
        match self {
            ModelView::BuiltIn(m) => m.call(name, s, w),
            ModelView::Spec(c) => {
                let mut inputs = [s, w].concat();
                inputs.extend(c.model.params.iter().map(|p| p.default));
                c.functions.get(name).tape.eval_f64(&inputs)
            }
        }
    }
}

fn call_compiled<M: Model>(m: &M, name: &str, s: &[f64], w: &[f64]) -> Vec<f64> {
    let (ns, nw, nq) = (M::NS, M::NW, M::NQ);
    let (np, nm) = (M::CONSTRAINTS.len(), M::MEASURES.len());
    let nz = ns + nw;
    let len = match name {
        "dynamics" => ns,
        "jac_s" => ns * ns,
        "mass_matrix" => nq * nq,
        "bias" => nq,
        "constraints" => np,
        "measures" => nm,
        "loads" => 6 * M::PAYLOADS.len(),
        "hessians" => M::HESSIAN_ROWS.len() * nz * nz,
        other => panic!("the CLI does not evaluate `{other}`"),
    };
    let mut out = vec![0.0; len];
    match name {
        "dynamics" => m.dynamics(s, w, &mut out),
        "jac_s" => m.jac_s(s, w, &mut out),
        "mass_matrix" => m.mass_matrix(s, w, &mut out),
        "bias" => m.bias(s, w, &mut out),
        "constraints" => m.constraints(s, w, &mut out),
        "measures" => m.measures(s, w, &mut out),
        "loads" => m.loads(s, w, &mut out),
        _ => m.hessians(s, w, &mut out),
    }
    out
}
