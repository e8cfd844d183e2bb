//! One view of a model for the CLI: a compiled built-in (generated code) or a
//! spec file (tape interpreter, no recompilation). Both expose the same
//! functions by name, so `eval` is written once.

use std::path::Path;
use vitrum::Model;
use vitrum_codegen::Compiled;

/// The built-in models, by CLI name.
pub const BUILT_IN: &[&str] = &["youbot-glass"];

/// A model the CLI can evaluate.
pub enum ModelView {
    /// The youBot + glass plate, compiled into this binary.
    YoubotGlass(vitrum_models::YoubotGlass),
    /// A spec file, interpreted.
    Spec(Box<Compiled>),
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
        match name {
            "youbot-glass" => Ok(ModelView::YoubotGlass(Default::default())),
            _ => Err(format!(
                "unknown model `{name}` (built-in models: {})",
                BUILT_IN.join(", ")
            )),
        }
    }

    /// `(NS, NW, NQ)`.
    pub fn dims(&self) -> (usize, usize, usize) {
        match self {
            ModelView::YoubotGlass(_) => {
                type M = vitrum_models::YoubotGlass;
                (M::NS, M::NW, M::NQ)
            }
            ModelView::Spec(c) => (c.model.ns(), c.model.nw(), c.model.nq()),
        }
    }

    /// Names of the smooth constraint pieces, the constraints and the payloads.
    pub fn names(&self) -> [Vec<String>; 3] {
        let own = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        match self {
            ModelView::YoubotGlass(_) => {
                type M = vitrum_models::YoubotGlass;
                [own(M::CONSTRAINTS), own(M::MEASURES), own(M::PAYLOADS)]
            }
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
            ModelView::YoubotGlass(m) => call_compiled(m, name, s, w),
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
