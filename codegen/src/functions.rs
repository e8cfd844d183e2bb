//! The functions generated for a model, each a [`Tape`].
//!
//! Every function reads the state `s = (θ, θ̇, u)` (explicit dynamics:
//! `s = (x, u)`), the disturbance `w` and
//! the parameters (and `load_integrands` also a payload point r); outputs are
//! flat, matrices row-major. `z = (s, w)` is the variable of the Hessians.

use crate::diff;
use crate::graph::{Id, Node};
use crate::model::{Dynamics, SymbolicModel};
use crate::symbols::{Sym, vars};
use crate::tape::Tape;

/// One generated function.
#[derive(Clone, Debug)]
pub struct Function {
    /// Its Rust name.
    pub name: &'static str,
    /// What it computes (doc comment of the emitted function).
    pub doc: String,
    /// Whether it also reads a payload point `r` (3 entries).
    pub reads_point: bool,
    /// The straight-line program.
    pub tape: Tape,
}

impl Function {
    /// Number of outputs.
    pub fn n_out(&self) -> usize {
        self.tape.outputs().len()
    }
}

/// Variables in tape-input order: s, w, parameters (then r, if `point`).
pub fn inputs(model: &SymbolicModel, point: bool) -> Vec<u32> {
    let mut v = vars(Sym::Coord, model.coordinates.len);
    v.extend(vars(Sym::Velocity, model.velocities()));
    v.extend(vars(Sym::Input, model.inputs.len));
    v.extend(vars(Sym::Disturbance, model.nw()));
    v.extend(vars(Sym::Param, model.params.len()));
    if point {
        v.extend(vars(Sym::PayloadPoint, 3));
    }
    v
}

/// The variables of `z = (s, w)`.
fn z_vars(model: &SymbolicModel) -> Vec<u32> {
    let mut v = inputs(model, false);
    v.truncate(model.ns() + model.nw());
    v
}

/// The generated functions of a model.
#[derive(Clone, Debug)]
pub struct ModelFunctions {
    /// All functions, in a fixed order (the runtime's `Model` trait relies
    /// on the names).
    pub functions: Vec<Function>,
    /// Rows of `f` whose Hessian is not identically zero (symbolically).
    pub hessian_rows: Vec<usize>,
}

impl ModelFunctions {
    /// The function called `name`.
    #[track_caller]
    pub fn get(&self, name: &str) -> &Function {
        self.functions
            .iter()
            .find(|f| f.name == name)
            .unwrap_or_else(|| panic!("no function `{name}`"))
    }
}

/// Builds every function of `model`.
pub fn model_functions(model: &mut SymbolicModel) -> ModelFunctions {
    let (ns, nw, nq) = (model.ns(), model.nw(), model.nq());
    let s_vars = inputs(model, false)[..ns].to_vec();
    let w_vars = vars(Sym::Disturbance, nw);
    let z = z_vars(model);
    let nz = z.len();
    let pieces: Vec<Id> = model.pieces().map(|p| p.value).collect();
    let g = &mut model.graph;

    let jac_s = diff::jacobian(g, &model.f, &s_vars);
    let jac_w = diff::jacobian(g, &model.f, &w_vars);
    let all_hess = diff::hessians(g, &model.f, &z);
    let blocks: Vec<&[Id]> = all_hess.chunks(nz * nz).collect();
    let rows: Vec<usize> = (0..ns)
        .filter(|&i| blocks[i].iter().any(|&h| g.node(h) != Node::Const(0)))
        .collect();
    let hess: Vec<Id> = rows
        .iter()
        .flat_map(|&i| blocks[i].iter().copied())
        .collect();
    let cjac = diff::jacobian(g, &pieces, &s_vars);
    let chess = diff::hessians(g, &pieces, &z);
    let loads: Vec<Id> = model
        .payloads
        .iter()
        .flat_map(|p| p.loads.force.iter().chain(&p.loads.moment))
        .copied()
        .collect();
    let integrands: Vec<Id> = model
        .payloads
        .iter()
        .flat_map(|p| p.integrands.force.iter().chain(&p.integrands.moment))
        .copied()
        .collect();
    let measures: Vec<Id> = model.constraints.iter().map(|c| c.measure).collect();
    let bounds: Vec<Id> = model.constraints.iter().map(|c| c.bound).collect();

    let (f_doc, mechanics) = match model.dynamics {
        Dynamics::Mechanical => ("`(θ̇ + w, Γ⁻¹(h + u), 0)`", ""),
        Dynamics::Explicit => (
            "`(der(x), der(u))` as the spec writes them",
            " Zero: explicit dynamics have no mechanics.",
        ),
    };
    let list: Vec<(&'static str, String, Vec<Id>, bool)> = vec![
        ("dynamics", format!("`f(s, w)` ({ns} entries): {f_doc}."), model.f.clone(), false),
        ("jac_s", format!("`∂f/∂s` ({ns}×{ns}, row-major)."), jac_s, false),
        ("jac_w", format!("`∂f/∂w` ({ns}×{nw}, row-major)."), jac_w, false),
        (
            "hessians",
            format!("`∇²_z fᵢ` for the rows `i` of `hessian_rows()`, z = (s, w): {} blocks of {nz}×{nz}.", rows.len()),
            hess,
            false,
        ),
        ("mass_matrix", format!("The mass matrix `Γ(θ)` ({nq}×{nq}, row-major).{mechanics}"), model.gamma.clone(), false),
        ("bias", format!("The bias `h(θ, θ̇)` ({nq} entries): `Γ θ̈ = h + u`.{mechanics}"), model.bias.clone(), false),
        ("energy", format!("`[Ek, Ep]`: kinetic and potential energy.{mechanics}"), model.energy.to_vec(), false),
        (
            "points",
            "World positions (3 each, `n_points()` of them): every body's centre of gravity in declaration order, then every box payload's eight corners.".into(),
            model.points.clone(),
            false,
        ),
        ("constraints", "Every smooth constraint piece `c(s, w) ≤ 0`, in `piece_names()` order.".into(), pieces, false),
        ("constraint_jac", format!("`∂c/∂s` of the pieces (rows of {ns})."), cjac, false),
        ("constraint_hessians", format!("`∇²_z c` of each piece ({nz}×{nz} blocks)."), chess, false),
        ("measures", "Each constraint's quantity as written (with `abs`), in `measure_names()` order.".into(), measures, false),
        ("measure_bounds", "Each constraint's bound, in `measure_names()` order.".into(), bounds, false),
        ("loads", "Per payload: `[F, M]` (world frame, M about the clamp point).".into(), loads, false),
        (
            "load_integrands",
            "Per payload: the integrands `[ρa(r), ρ(R̂(r) − R̂₀) × a(r)]` of `[F, M]` at body point r.".into(),
            integrands,
            true,
        ),
    ];
    let (plain, with_point) = (inputs(model, false), inputs(model, true));
    let functions = list
        .into_iter()
        .map(|(name, doc, outputs, reads_point)| {
            let ins = if reads_point { &with_point } else { &plain };
            Function {
                name,
                doc,
                reads_point,
                tape: Tape::new(&model.graph, &outputs, ins),
            }
        })
        .collect();
    ModelFunctions {
        functions,
        hessian_rows: rows,
    }
}
