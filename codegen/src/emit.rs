//! Rust emission from tapes.
//!
//! Each [`Function`] becomes one straight-line `fn` generic over
//! `Scalar`, one `let` per tape slot. The model becomes a unit-like struct
//! holding its `…Params`, and an `impl Model` that forwards to those
//! functions. Generated code names the runtime only through
//! `::vitrum::__private`.
//!
//! The output is text (not a token stream) so that `vitrum expand` prints it
//! as it is compiled and tests can read it; the macros parse it once.

use crate::functions::{Function, ModelFunctions};
use crate::graph::Node;
use crate::model::SymbolicModel;
use crate::tables::Tables;
use std::fmt::Write as _;

/// The runtime path generated code uses.
const RT: &str = "::vitrum::__private";

/// The Rust source of `model`: `…Params`, the model struct and its `Model` impl.
///
/// Each of `spec_files` is embedded with `include_str!` so that Cargo
/// rebuilds the calling crate when the spec changes.
pub fn emit_model(model: &SymbolicModel, fns: &ModelFunctions, spec_files: &[&str]) -> String {
    let name = &model.name;
    let params = format!("{name}Params");
    let module = format!("__vitrum_{name}");
    let mut out = String::new();
    let w = &mut out;
    for path in spec_files {
        let _ = writeln!(w, "const _: &str = ::core::include_str!({path:?});");
    }
    emit_params(w, model, &params);

    let _ = writeln!(
        w,
        "/// The `{name}` model, compiled from its spec by Vitrum."
    );
    let _ = writeln!(w, "#[derive(Clone, Debug, Default, PartialEq)]");
    let _ = writeln!(
        w,
        "pub struct {name} {{\n    /// Parameters (the spec's values by default).\n    pub params: {params},\n}}\n"
    );

    let t = Tables::new(model, fns);
    let (ns, nw) = (t.ns, t.nw);
    let list = |it: &mut dyn Iterator<Item = String>| it.collect::<Vec<_>>().join(", ");
    let names =
        |it: &[String]| list(&mut it.iter().map(|s| format!("{RT}::Name::Borrowed({s:?})")));
    let numbers = |it: &[usize]| list(&mut it.iter().map(usize::to_string));
    let negations = list(&mut t.piece_negations.iter().map(|n| format!("{n:?}")));
    let outputs =
        list(&mut (t.functions.iter()).map(|(f, n)| format!("({RT}::Name::Borrowed({f:?}), {n})")));
    let _ = writeln!(
        w,
        "impl {name} {{\n    /// Inputs u and controls v = u̇.\n    pub const NQ: usize = {};\n    \
         /// States.\n    pub const NS: usize = {ns};\n    /// Disturbances.\n    pub const NW: usize = {nw};\n}}\n",
        t.nq
    );
    let _ = writeln!(w, "impl {RT}::Model for {name} {{");
    let _ = writeln!(w, "    type Params = {params};");
    let table = |w: &mut String, method: &str, ty: &str, value: String| {
        let _ = writeln!(w, "    fn {method}(&self) -> {ty} {{ {value} }}");
    };
    let named = format!("&[{RT}::Name]");
    table(w, "name", "&str", format!("{name:?}"));
    table(w, "nq", "usize", t.nq.to_string());
    table(w, "ns", "usize", ns.to_string());
    table(w, "nw", "usize", nw.to_string());
    table(w, "mechanical", "bool", t.mechanical.to_string());
    table(
        w,
        "hessian_rows",
        "&[usize]",
        format!("&[{}]", numbers(&t.hessian_rows)),
    );
    table(w, "piece_names", &named, format!("&[{}]", names(&t.pieces)));
    table(
        w,
        "measure_names",
        &named,
        format!("&[{}]", names(&t.measures)),
    );
    table(
        w,
        "piece_measures",
        "&[usize]",
        format!("&[{}]", numbers(&t.piece_measures)),
    );
    table(
        w,
        "piece_negations",
        "&[Option<usize>]",
        format!("&[{negations}]"),
    );
    table(
        w,
        "payload_names",
        &named,
        format!("&[{}]", names(&t.payloads)),
    );
    table(w, "n_points", "usize", t.n_points.to_string());
    table(
        w,
        "function_outputs",
        &format!("&[({RT}::Name, usize)]"),
        format!("&[{outputs}]"),
    );
    let _ = writeln!(w, "    fn params(&self) -> &{params} {{ &self.params }}");
    let _ = writeln!(
        w,
        "    fn params_mut(&mut self) -> &mut {params} {{ &mut self.params }}"
    );
    for f in &fns.functions {
        let (point_param, point_arg) = if f.reads_point {
            (", r: &[S]", format!(", {RT}::array::<S, 3>(r)"))
        } else {
            ("", String::new())
        };
        let _ = writeln!(
            w,
            "    #[inline]\n    fn {n}<S: {RT}::Scalar>(&self, s: &[S], w: &[S]{point_param}, out: &mut [S]) {{\n        \
             {module}::{n}(&self.params, {RT}::array::<S, {ns}>(s), {RT}::array::<S, {nw}>(w){point_arg}, \
             {RT}::array_mut::<S, {k}>(out))\n    }}",
            n = f.name,
            k = f.n_out(),
        );
    }
    emit_call(w, fns);
    let _ = writeln!(w, "}}\n");

    let _ = writeln!(
        w,
        "#[doc(hidden)]\n#[allow(non_snake_case, unused_variables, clippy::all)]\nmod {module} {{"
    );
    let _ = writeln!(w, "    use super::{params};");
    for f in &fns.functions {
        emit_function(w, model, f, &params);
    }
    let _ = writeln!(w, "}}");
    out
}

/// `Model::call`: every function by its name.
fn emit_call(w: &mut String, fns: &ModelFunctions) {
    let _ = writeln!(
        w,
        "    fn call<S: {RT}::Scalar>(&self, name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) -> bool {{\n        \
         match name {{"
    );
    for f in &fns.functions {
        let point = if f.reads_point { ", r" } else { "" };
        let _ = writeln!(
            w,
            "            {:?} => self.{n}(s, w{point}, out),",
            f.name,
            n = f.name
        );
    }
    let _ = writeln!(
        w,
        "            _ => return false,\n        }}\n        true\n    }}"
    );
}

fn emit_params(w: &mut String, model: &SymbolicModel, params: &str) {
    let _ = writeln!(
        w,
        "/// Parameters of the `{}` model; the defaults are the spec's values.",
        model.name
    );
    let _ = writeln!(
        w,
        "#[derive(Clone, Copy, Debug, PartialEq)]\n#[allow(non_snake_case)]"
    );
    let _ = writeln!(w, "pub struct {params} {{");
    for p in &model.params {
        let _ = writeln!(
            w,
            "    /// `{}` (spec default {:?}).\n    pub {}: f64,",
            p.name, p.default, p.name
        );
    }
    let _ = writeln!(w, "}}\n");
    let _ = writeln!(
        w,
        "impl ::core::default::Default for {params} {{\n    fn default() -> Self {{\n        Self {{"
    );
    for p in &model.params {
        let _ = writeln!(w, "            {}: {:?},", p.name, p.default);
    }
    let _ = writeln!(w, "        }}\n    }}\n}}\n");
    let names = model
        .params
        .iter()
        .map(|p| format!("{RT}::Name::Borrowed({:?})", p.name))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(w, "impl {RT}::Parameters for {params} {{");
    let _ = writeln!(w, "    fn names(&self) -> &[{RT}::Name] {{ &[{names}] }}");
    let _ = writeln!(
        w,
        "    fn get(&self, index: usize) -> f64 {{\n        match index {{"
    );
    for (i, p) in model.params.iter().enumerate() {
        let _ = writeln!(w, "            {i} => self.{},", p.name);
    }
    let _ = writeln!(
        w,
        "            _ => panic!(\"parameter index {{index}} out of range\"),\n        }}\n    }}"
    );
    let _ = writeln!(
        w,
        "    fn set(&mut self, index: usize, value: f64) {{\n        match index {{"
    );
    for (i, p) in model.params.iter().enumerate() {
        let _ = writeln!(w, "            {i} => self.{} = value,", p.name);
    }
    let _ = writeln!(
        w,
        "            _ => panic!(\"parameter index {{index}} out of range\"),\n        }}\n    }}\n}}\n"
    );
}

/// Instructions per emitted part. rustc's time (and LLVM's debug-info
/// recursion, which overflows on tens of thousands of nested `let` scopes)
/// grows faster than linearly in function size, so long tapes are split.
/// Measured limit: 3000 already crashes rustc in debug builds (SIGSEGV in
/// LLVM's DWARF emission), although unsplit `jac_s` (2556) would run 18 %
/// faster in release (bench/README.md).
pub const PART_SIZE: usize = 1500;

/// One function: `fn name<S: Scalar>(p, s, w[, r], out)`.
///
/// Constants and inputs are written inline where used; every other slot is
/// a `let`. A tape longer than [`PART_SIZE`] becomes a chain of `name_partK`
/// functions; slots used after their own part travel in an array `t`.
fn emit_function(w: &mut String, model: &SymbolicModel, f: &Function, params: &str) {
    let (ns, nw) = (model.ns(), model.nw());
    let nodes = f.tape.nodes();
    let ops: Vec<usize> = (0..nodes.len()).filter(|&i| !is_leaf(nodes[i])).collect();
    let part_of = {
        let mut part = vec![usize::MAX; nodes.len()];
        for (k, &i) in ops.iter().enumerate() {
            part[i] = k / PART_SIZE;
        }
        part
    };
    let n_parts = ops.len().div_ceil(PART_SIZE).max(1);
    // Slots read by a later part, or outputs of a part other than the last.
    let mut shared: Vec<Option<usize>> = vec![None; nodes.len()];
    let mut n_shared = 0;
    let mut share = |i: usize, shared: &mut Vec<Option<usize>>| {
        if shared[i].is_none() {
            shared[i] = Some(n_shared);
            n_shared += 1;
        }
    };
    if n_parts > 1 {
        for &i in &ops {
            for c in nodes[i].children() {
                if !is_leaf(nodes[c.index()]) && part_of[c.index()] < part_of[i] {
                    share(c.index(), &mut shared);
                }
            }
        }
    }
    let point = if f.reads_point { ", r: &[S; 3]" } else { "" };
    let point_arg = if f.reads_point { ", r" } else { "" };
    let sig = |name: &str, extra: &str| {
        format!(
            "pub fn {name}<S: {RT}::Scalar>(p: &{params}, s: &[S; {ns}], w: &[S; {nw}]{point}{extra}, out: &mut [S; {}])",
            f.n_out()
        )
    };
    let _ = writeln!(w, "    /// {}", f.doc);
    if n_parts == 1 {
        let _ = writeln!(w, "    {} {{", sig(f.name, ""));
        emit_part(w, model, f, &part_of, &shared, 0);
        let _ = writeln!(w, "    }}");
        return;
    }
    let _ = writeln!(w, "    {} {{", sig(f.name, ""));
    let _ = writeln!(w, "        let mut t = [S::from_f64(0.0); {n_shared}];");
    for k in 0..n_parts {
        let _ = writeln!(
            w,
            "        {}_part{k}(p, s, w{point_arg}, &mut t, out);",
            f.name
        );
    }
    let _ = writeln!(w, "    }}");
    for k in 0..n_parts {
        let _ = writeln!(
            w,
            "    #[inline(never)]\n    {} {{",
            sig(
                &format!("{}_part{k}", f.name),
                &format!(", t: &mut [S; {n_shared}]")
            )
        );
        emit_part(w, model, f, &part_of, &shared, k);
        let _ = writeln!(w, "    }}");
    }
}

fn is_leaf(node: Node) -> bool {
    matches!(node, Node::Const(_) | Node::Var(_))
}

/// The body of part `k`: its `let`s, its writes to `t`, and the outputs it defines.
fn emit_part(
    w: &mut String,
    model: &SymbolicModel,
    f: &Function,
    part_of: &[usize],
    shared: &[Option<usize>],
    k: usize,
) {
    let nodes = f.tape.nodes();
    let (ns, nw, np) = (model.ns(), model.nw(), model.params.len());
    let leaf = |node: Node| match node {
        Node::Const(bits) => format!("S::from_f64({:?})", f64::from_bits(bits)),
        Node::Var(v) => {
            let v = v as usize;
            if v < ns {
                format!("s[{v}]")
            } else if v < ns + nw {
                format!("w[{}]", v - ns)
            } else if v < ns + nw + np {
                format!("S::from_f64(p.{})", model.params[v - ns - nw].name)
            } else {
                format!("r[{}]", v - ns - nw - np)
            }
        }
        _ => unreachable!("not a leaf"),
    };
    let x = |id: crate::graph::Id| {
        let i = id.index();
        if is_leaf(nodes[i]) {
            leaf(nodes[i])
        } else if part_of[i] == k {
            format!("x{i}")
        } else {
            format!("t[{}]", shared[i].expect("shared slot"))
        }
    };
    for (i, &node) in nodes.iter().enumerate() {
        if is_leaf(node) || part_of[i] != k {
            continue;
        }
        let rhs = match node {
            Node::Add(a, b) => format!("{} + {}", x(a), x(b)),
            Node::Sub(a, b) => format!("{} - {}", x(a), x(b)),
            Node::Mul(a, b) => format!("{} * {}", x(a), x(b)),
            Node::Div(a, b) => format!("{} / {}", x(a), x(b)),
            Node::Neg(a) => format!("-{}", x(a)),
            Node::Powi(a, 2) => format!("{RT}::Scalar::sqr({})", x(a)),
            Node::Powi(a, n) => format!("{RT}::Scalar::powi({}, {n})", x(a)),
            Node::Sqrt(a) => format!("{RT}::Scalar::sqrt({})", x(a)),
            Node::Sin(a) => format!("{RT}::Scalar::sin({})", x(a)),
            Node::Cos(a) => format!("{RT}::Scalar::cos({})", x(a)),
            Node::Abs(a) => format!("{RT}::Scalar::abs({})", x(a)),
            Node::Const(_) | Node::Var(_) => unreachable!(),
        };
        let _ = writeln!(w, "        let x{i} = {rhs};");
        if let Some(j) = shared[i] {
            let _ = writeln!(w, "        t[{j}] = x{i};");
        }
    }
    let last = part_of
        .iter()
        .filter(|&&p| p != usize::MAX)
        .max()
        .copied()
        .unwrap_or(0);
    for (o, id) in f.tape.outputs().iter().enumerate() {
        let i = id.index();
        let defined_here = if is_leaf(nodes[i]) {
            k == last
        } else {
            part_of[i] == k
        };
        if defined_here {
            let _ = writeln!(w, "        out[{o}] = {};", x(*id));
        }
    }
}
