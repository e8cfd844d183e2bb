//! One view of a model for the CLI: a compiled built-in (generated code) or a
//! spec file ([`vitrum::Interpreted`], no recompilation). Both are
//! [`Model`]s, so `eval` is written once, on this object-safe view of them.

use std::path::Path;
use vitrum::Model;
use vitrum_models::WithModel;

/// A model's sizes, names and functions by name: what `eval` needs of any
/// [`Model`], as an object.
pub trait Evaluate {
    /// `(ns, nw, nq)`.
    fn dims(&self) -> (usize, usize, usize);
    /// Names of the smooth constraint pieces, the constraints and the payloads.
    fn names(&self) -> [Vec<String>; 3];
    /// Evaluates the function called `name` at `(s, w)`.
    fn call(&self, name: &str, s: &[f64], w: &[f64]) -> Vec<f64>;
}

impl<M: Model> Evaluate for M {
    fn dims(&self) -> (usize, usize, usize) {
        (self.ns(), self.nw(), self.nq())
    }

    fn names(&self) -> [Vec<String>; 3] {
        let own = |v: &[vitrum::Name]| v.iter().map(|s| s.to_string()).collect();
        [
            own(self.piece_names()),
            own(self.measure_names()),
            own(self.payload_names()),
        ]
    }

    fn call(&self, name: &str, s: &[f64], w: &[f64]) -> Vec<f64> {
        let (_, len) = (self.function_outputs().iter())
            .find(|(f, _)| *f == name)
            .unwrap_or_else(|| panic!("the model has no function `{name}`"));
        let mut out = vec![0.0; *len];
        Model::call(self, name, s, w, &[], &mut out);
        out
    }
}

/// A model the CLI can evaluate.
pub type ModelView = Box<dyn Evaluate>;

/// The registry's visitor that boxes the model it is given.
struct Boxed;

impl WithModel for Boxed {
    type Output = ModelView;
    fn run<M: Model + Clone + 'static>(self, model: M) -> ModelView {
        Box::new(model)
    }
}

/// A built-in model by name.
pub fn built_in(name: &str) -> Result<ModelView, String> {
    vitrum_models::with_model(name, Boxed).map_err(|unknown| unknown.to_string())
}

/// The model of a spec file, interpreted; errors are rendered with
/// file:line:col.
pub fn spec(path: &Path) -> Result<ModelView, String> {
    Ok(Box::new(vitrum::Interpreted::from_file(path)?))
}
