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

/// Reads and compiles a spec file and the files it includes; errors are
/// rendered with file:line:col.
pub fn compile_file(path: &Path) -> Result<Compiled, String> {
    vitrum_codegen::compile_file(path, &path.display().to_string()).map_err(|e| e.to_string())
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
    let (_, len) = (M::FUNCTIONS.iter())
        .find(|(f, _)| *f == name)
        .unwrap_or_else(|| panic!("the model has no function `{name}`"));
    let mut out = vec![0.0; *len];
    m.call(name, s, w, &[], &mut out);
    out
}
