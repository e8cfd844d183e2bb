//! A model read at run time: a spec file compiled to tapes by the model
//! compiler and interpreted, with no Rust generated or built — for the
//! edit, solve, look, edit loop of writing a new model.
//!
//! The tapes are the ones the code generator emits, so an interpreted model
//! computes what its compiled twin computes, operation for operation (the
//! same instructions in the same order, hence the same floating-point
//! results); it is slower by the interpreter's dispatch and, per call, two
//! small allocations (the inputs and the work slots: the methods take
//! `&self` and are generic over the scalar, so no scratch can be kept).
//! `bench/README.md` gives the measured ratio.

use crate::model::{Model, Name, Parameters};
use std::path::Path;
use std::sync::Arc;
use vitrum_codegen::{Compiled, Tables, Tape};
use vitrum_scalar::Scalar;

/// The parameters of an [`Interpreted`] model: the spec's names, and values
/// that start at the spec's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct InterpretedParams {
    names: Arc<[Name]>,
    values: Vec<f64>,
}

impl Parameters for InterpretedParams {
    fn names(&self) -> &[Name] {
        &self.names
    }

    fn get(&self, index: usize) -> f64 {
        self.values[index]
    }

    fn set(&mut self, index: usize, value: f64) {
        self.values[index] = value;
    }
}

/// What every copy of one interpreted model shares: its tables and tapes.
#[derive(Debug)]
struct Shared {
    name: String,
    sizes: [usize; 4],
    mechanical: bool,
    hessian_rows: Vec<usize>,
    pieces: Vec<Name>,
    measures: Vec<Name>,
    piece_measures: Vec<usize>,
    piece_negations: Vec<Option<usize>>,
    payloads: Vec<Name>,
    functions: Vec<(Name, usize)>,
    tapes: Vec<Tape>,
}

/// A spec's model, interpreted; a [`Model`] like a compiled one.
#[derive(Clone, Debug)]
pub struct Interpreted {
    shared: Arc<Shared>,
    params: InterpretedParams,
}

impl Interpreted {
    /// The model of a compiled spec, at its parameters' defaults.
    pub fn new(compiled: &Compiled) -> Interpreted {
        let t = Tables::new(&compiled.model, &compiled.functions);
        let names = |v: Vec<String>| v.into_iter().map(Name::Owned).collect();
        let (param_names, values) = t.params.into_iter().unzip::<_, _, Vec<_>, _>();
        let shared = Shared {
            name: t.name,
            sizes: [t.nq, t.ns, t.nw, t.n_points],
            mechanical: t.mechanical,
            hessian_rows: t.hessian_rows,
            pieces: names(t.pieces),
            measures: names(t.measures),
            piece_measures: t.piece_measures,
            piece_negations: t.piece_negations,
            payloads: names(t.payloads),
            functions: (t.functions.into_iter())
                .map(|(n, len)| (Name::Owned(n), len))
                .collect(),
            tapes: (compiled.functions.functions.iter())
                .map(|f| f.tape.clone())
                .collect(),
        };
        Interpreted {
            shared: Arc::new(shared),
            params: InterpretedParams {
                names: param_names.into_iter().map(Name::Owned).collect(),
                values,
            },
        }
    }

    /// Reads the spec file at `path` (and the files it includes); errors are
    /// rendered with their file, line and column.
    pub fn from_file(path: &Path) -> Result<Interpreted, String> {
        vitrum_codegen::compile_file(path, &path.display().to_string())
            .map(|c| Interpreted::new(&c))
            .map_err(|e| e.to_string())
    }

    /// Evaluates the function called `name` at `(s, w)` (and the payload
    /// point `r`, read by `load_integrands` only); `false` if there is none.
    /// The function is found by name: 15 short comparisons, nothing beside
    /// a tape's thousands of instructions.
    #[track_caller]
    fn eval<S: Scalar>(&self, name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) -> bool {
        let m = &*self.shared;
        let Some(k) = m.functions.iter().position(|(f, _)| f == name) else {
            return false;
        };
        let [_, ns, nw, _] = m.sizes;
        assert_eq!(s.len(), ns, "expected a state of length {ns}");
        assert_eq!(w.len(), nw, "expected a disturbance of length {nw}");
        let tape = &m.tapes[k];
        let mut inputs = Vec::with_capacity(tape.n_inputs());
        inputs.extend_from_slice(s);
        inputs.extend_from_slice(w);
        inputs.extend(self.params.values.iter().map(|&p| S::from_f64(p)));
        if inputs.len() < tape.n_inputs() {
            assert_eq!(r.len(), 3, "expected a payload point of length 3");
            inputs.extend_from_slice(r);
        }
        tape.eval(&inputs, out, &mut Vec::with_capacity(tape.nodes().len()));
        true
    }

    /// [`Interpreted::eval`] of one of the trait's functions.
    #[track_caller]
    fn function<S: Scalar>(&self, name: &str, s: &[S], w: &[S], out: &mut [S]) {
        assert!(self.eval(name, s, w, &[], out), "no function `{name}`");
    }
}

impl Model for Interpreted {
    type Params = InterpretedParams;

    fn name(&self) -> &str {
        &self.shared.name
    }
    fn nq(&self) -> usize {
        self.shared.sizes[0]
    }
    fn ns(&self) -> usize {
        self.shared.sizes[1]
    }
    fn nw(&self) -> usize {
        self.shared.sizes[2]
    }
    fn mechanical(&self) -> bool {
        self.shared.mechanical
    }
    fn hessian_rows(&self) -> &[usize] {
        &self.shared.hessian_rows
    }
    fn piece_names(&self) -> &[Name] {
        &self.shared.pieces
    }
    fn measure_names(&self) -> &[Name] {
        &self.shared.measures
    }
    fn piece_measures(&self) -> &[usize] {
        &self.shared.piece_measures
    }
    fn piece_negations(&self) -> &[Option<usize>] {
        &self.shared.piece_negations
    }
    fn payload_names(&self) -> &[Name] {
        &self.shared.payloads
    }
    fn n_points(&self) -> usize {
        self.shared.sizes[3]
    }
    fn function_outputs(&self) -> &[(Name, usize)] {
        &self.shared.functions
    }

    fn params(&self) -> &InterpretedParams {
        &self.params
    }
    fn params_mut(&mut self) -> &mut InterpretedParams {
        &mut self.params
    }

    fn dynamics<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("dynamics", s, w, out)
    }
    fn jac_s<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("jac_s", s, w, out)
    }
    fn jac_w<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("jac_w", s, w, out)
    }
    fn hessians<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("hessians", s, w, out)
    }
    fn mass_matrix<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("mass_matrix", s, w, out)
    }
    fn bias<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("bias", s, w, out)
    }
    fn energy<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("energy", s, w, out)
    }
    fn points<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("points", s, w, out)
    }
    fn constraints<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("constraints", s, w, out)
    }
    fn constraint_jac<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("constraint_jac", s, w, out)
    }
    fn constraint_hessians<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("constraint_hessians", s, w, out)
    }
    fn measures<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("measures", s, w, out)
    }
    fn measure_bounds<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("measure_bounds", s, w, out)
    }
    fn loads<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]) {
        self.function("loads", s, w, out)
    }
    fn load_integrands<S: Scalar>(&self, s: &[S], w: &[S], r: &[S], out: &mut [S]) {
        assert!(self.eval("load_integrands", s, w, r, out));
    }

    fn call<S: Scalar>(&self, name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) -> bool {
        self.eval(name, s, w, r, out)
    }
}
