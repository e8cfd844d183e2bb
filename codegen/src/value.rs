//! Symbolic scalars, vectors and matrices over a [`Graph`].
//!
//! A matrix built from elementary rotations remembers its factors
//! `R = R_{a₁}(φ₁) ⋯ R_{aₙ}(φₙ)`, so that the body angular velocity can be
//! derived in closed form (see [`mechanics`](crate::mechanics)).

use crate::graph::{Graph, Id};

/// A coordinate axis.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// Index of the axis (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A dense row-major matrix of expressions.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Entries, row-major.
    pub data: Vec<Id>,
    /// Elementary-rotation factors `(axis, angle)`, left to right, when the
    /// matrix is known to be their product.
    pub rotation: Option<Vec<(Axis, Id)>>,
}

impl Matrix {
    /// A matrix without known structure.
    pub fn new(rows: usize, cols: usize, data: Vec<Id>) -> Self {
        assert_eq!(data.len(), rows * cols);
        Matrix {
            rows,
            cols,
            data,
            rotation: None,
        }
    }

    /// Entry (i, j).
    pub fn at(&self, i: usize, j: usize) -> Id {
        self.data[i * self.cols + j]
    }

    /// Column j.
    pub fn column(&self, j: usize) -> Vec<Id> {
        (0..self.rows).map(|i| self.at(i, j)).collect()
    }
}

/// The value of a spec expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar.
    Scalar(Id),
    /// A column vector.
    Vector(Vec<Id>),
    /// A matrix.
    Matrix(Matrix),
}

impl Value {
    /// `scalar`, `3-vector` or `3×3 matrix`, for messages.
    pub fn describe(&self) -> String {
        match self {
            Value::Scalar(_) => "a scalar".into(),
            Value::Vector(v) => format!("a {}-vector", v.len()),
            Value::Matrix(m) => format!("a {}×{} matrix", m.rows, m.cols),
        }
    }
}

/// The elementary rotation `R_axis(φ)` (right-handed, standard form).
pub fn rotation(g: &mut Graph, axis: Axis, angle: Id) -> Matrix {
    let (c, s) = (g.cos(angle), g.sin(angle));
    let ns = g.neg(s);
    let (zero, one) = (g.constant(0.0), g.constant(1.0));
    let data = match axis {
        Axis::X => vec![one, zero, zero, zero, c, ns, zero, s, c],
        Axis::Y => vec![c, zero, s, zero, one, zero, ns, zero, c],
        Axis::Z => vec![c, ns, zero, s, c, zero, zero, zero, one],
    };
    Matrix {
        rows: 3,
        cols: 3,
        data,
        rotation: Some(vec![(axis, angle)]),
    }
}

/// The unit vector along `axis`.
pub fn unit(g: &mut Graph, axis: Axis) -> Vec<Id> {
    (0..3)
        .map(|i| g.constant(if i == axis.index() { 1.0 } else { 0.0 }))
        .collect()
}

/// `Σᵢ aᵢ bᵢ`.
pub fn dot(g: &mut Graph, a: &[Id], b: &[Id]) -> Id {
    debug_assert_eq!(a.len(), b.len());
    let terms: Vec<Id> = a.iter().zip(b).map(|(&x, &y)| g.prod(x, y)).collect();
    g.sum_all(terms)
}

/// `a × b` for 3-vectors.
pub fn cross(g: &mut Graph, a: &[Id], b: &[Id]) -> Vec<Id> {
    let mut c = |i: usize, j: usize| {
        let l = g.prod(a[i], b[j]);
        let r = g.prod(a[j], b[i]);
        g.difference(l, r)
    };
    vec![c(1, 2), c(2, 0), c(0, 1)]
}

/// `a + b` or `a − b` entrywise (`sign = ±1`).
pub fn combine(g: &mut Graph, a: &[Id], b: &[Id], subtract: bool) -> Vec<Id> {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| {
            if subtract {
                g.difference(x, y)
            } else {
                g.sum(x, y)
            }
        })
        .collect()
}

/// `s · v` entrywise.
pub fn scale(g: &mut Graph, s: Id, v: &[Id]) -> Vec<Id> {
    v.iter().map(|&x| g.prod(s, x)).collect()
}

/// `A · B`; rotation factors concatenate when both are known rotations.
pub fn matmul(g: &mut Graph, a: &Matrix, b: &Matrix) -> Matrix {
    debug_assert_eq!(a.cols, b.rows);
    let mut data = Vec::with_capacity(a.rows * b.cols);
    for i in 0..a.rows {
        for j in 0..b.cols {
            let row: Vec<Id> = (0..a.cols).map(|k| a.at(i, k)).collect();
            data.push(dot(g, &row, &b.column(j)));
        }
    }
    let rotation = match (&a.rotation, &b.rotation) {
        (Some(x), Some(y)) => Some(x.iter().chain(y).copied().collect()),
        _ => None,
    };
    Matrix {
        rows: a.rows,
        cols: b.cols,
        data,
        rotation,
    }
}

/// `A · v`.
pub fn matvec(g: &mut Graph, a: &Matrix, v: &[Id]) -> Vec<Id> {
    debug_assert_eq!(a.cols, v.len());
    (0..a.rows)
        .map(|i| {
            let row: Vec<Id> = (0..a.cols).map(|k| a.at(i, k)).collect();
            dot(g, &row, v)
        })
        .collect()
}

/// `Aᵀ` (the transpose of a rotation product is the reversed product of the
/// inverse rotations).
pub fn transpose(g: &mut Graph, a: &Matrix) -> Matrix {
    let data = (0..a.cols)
        .flat_map(|j| (0..a.rows).map(move |i| (i, j)))
        .map(|(i, j)| a.at(i, j));
    let rotation = a.rotation.as_ref().map(|f| {
        f.iter()
            .rev()
            .map(|&(axis, angle)| (axis, g.neg(angle)))
            .collect()
    });
    Matrix {
        rows: a.cols,
        cols: a.rows,
        data: data.collect(),
        rotation,
    }
}

/// `diag(d)`.
pub fn diag(g: &mut Graph, d: &[Id]) -> Matrix {
    let n = d.len();
    let zero = g.constant(0.0);
    let data = (0..n * n)
        .map(|k| if k / n == k % n { d[k / n] } else { zero })
        .collect();
    Matrix::new(n, n, data)
}
