//! Simplification and hash-consing (CSE) preserve values: random expression
//! trees evaluated naively agree with the simplified DAG run as a tape.

use proptest::prelude::*;
use vitrum_codegen::{Graph, Id, Tape};

/// An expression tree, independent of the engine.
#[derive(Clone, Debug)]
enum Expr {
    Const(f64),
    Var(u32),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    /// `a / (1 + b²)`: denominators stay ≥ 1, so values stay well conditioned.
    Div(Box<Expr>, Box<Expr>),
    Neg(Box<Expr>),
    Powi(Box<Expr>, i32),
    Sin(Box<Expr>),
    Cos(Box<Expr>),
    /// `√(1 + a²)`.
    Sqrt(Box<Expr>),
}

fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        prop_oneof![
            Just(0.0),
            Just(1.0),
            Just(-1.0),
            Just(2.0),
            Just(0.5),
            -3.0..3.0f64
        ]
        .prop_map(Expr::Const),
        (0u32..3).prop_map(Expr::Var),
    ];
    leaf.prop_recursive(5, 48, 2, |inner| {
        let b = |e: Expr| Box::new(e);
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Expr::Add(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Expr::Sub(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Expr::Mul(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Expr::Div(b(x), b(y))),
            inner.clone().prop_map(move |x| Expr::Neg(b(x))),
            (inner.clone(), 0i32..4).prop_map(move |(x, n)| Expr::Powi(b(x), n)),
            inner.clone().prop_map(move |x| Expr::Sin(b(x))),
            inner.clone().prop_map(move |x| Expr::Cos(b(x))),
            inner.prop_map(move |x| Expr::Sqrt(b(x))),
        ]
    })
}

/// Direct recursive evaluation, and a magnitude bound (the same tree on
/// absolute values) that scales the rounding tolerance.
fn naive(e: &Expr, x: &[f64]) -> (f64, f64) {
    use Expr::*;
    match e {
        Const(c) => (*c, c.abs()),
        Var(v) => (x[*v as usize], x[*v as usize].abs()),
        Add(a, b) | Sub(a, b) => {
            let ((va, ma), (vb, mb)) = (naive(a, x), naive(b, x));
            (
                if matches!(e, Add(..)) {
                    va + vb
                } else {
                    va - vb
                },
                ma + mb,
            )
        }
        Mul(a, b) => {
            let ((va, ma), (vb, mb)) = (naive(a, x), naive(b, x));
            (va * vb, ma * mb)
        }
        Div(a, b) => {
            let ((va, ma), (vb, mb)) = (naive(a, x), naive(b, x));
            (va / (1.0 + vb * vb), ma * (1.0 + 2.0 * mb * mb))
        }
        Neg(a) => {
            let (v, m) = naive(a, x);
            (-v, m)
        }
        Powi(a, n) => {
            let (v, m) = naive(a, x);
            (v.powi(*n), m.powi(*n) * (*n as f64 + 1.0))
        }
        Sin(a) | Cos(a) => {
            let (v, m) = naive(a, x);
            (
                if matches!(e, Sin(..)) {
                    v.sin()
                } else {
                    v.cos()
                },
                1.0 + m,
            )
        }
        Sqrt(a) => {
            let (v, m) = naive(a, x);
            ((1.0 + v * v).sqrt(), 1.0 + m)
        }
    }
}

fn build(g: &mut Graph, e: &Expr) -> Id {
    use Expr::*;
    match e {
        Const(c) => g.constant(*c),
        Var(v) => g.var(*v),
        Add(a, b) => {
            let (a, b) = (build(g, a), build(g, b));
            g.sum(a, b)
        }
        Sub(a, b) => {
            let (a, b) = (build(g, a), build(g, b));
            g.difference(a, b)
        }
        Mul(a, b) => {
            let (a, b) = (build(g, a), build(g, b));
            g.prod(a, b)
        }
        Div(a, b) => {
            let (a, b) = (build(g, a), build(g, b));
            let one = g.constant(1.0);
            let b2 = g.powi(b, 2);
            let den = g.sum(one, b2);
            g.quot(a, den)
        }
        Neg(a) => {
            let a = build(g, a);
            g.neg(a)
        }
        Powi(a, n) => {
            let a = build(g, a);
            g.powi(a, *n)
        }
        Sin(a) => {
            let a = build(g, a);
            g.sin(a)
        }
        Cos(a) => {
            let a = build(g, a);
            g.cos(a)
        }
        Sqrt(a) => {
            let a = build(g, a);
            let one = g.constant(1.0);
            let a2 = g.powi(a, 2);
            let s = g.sum(one, a2);
            g.sqrt(s)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn simplified_dag_evaluates_like_the_tree(
        e in expr(),
        // The same tree twice in one graph: the second is fully shared.
        x in proptest::array::uniform3(-2.0..2.0f64),
    ) {
        let mut g = Graph::new();
        let root = build(&mut g, &e);
        let len = g.len();
        let again = build(&mut g, &e);
        prop_assert_eq!(root, again, "hash-consing must return the same node");
        prop_assert_eq!(g.len(), len, "rebuilding an equal tree adds no node");
        let tape = Tape::new(&g, &[root], &[0, 1, 2]);
        let got = tape.eval_f64(&x)[0];
        let (want, magnitude) = naive(&e, &x);
        prop_assert!(
            (got - want).abs() <= 1e-12 * (1.0 + magnitude),
            "tape {} vs tree {} (magnitude {}) for {:?}", got, want, magnitude, e
        );
    }
}
