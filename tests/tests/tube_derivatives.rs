//! The tube ODE (10) and the tightened path constraints, with their
//! derivatives: the rate against the unscaled formula written with nalgebra,
//! tangents and adjoints against central differences, weighted Hessians
//! (with their third-order terms) against differences of the gradients — on
//! the youBot (w on the velocity, B constant) and on a two-link arm with w
//! on the torque (B depends on θ).

mod common;

use common::{assert_columns_match, close, rng};
use nalgebra::DMatrix;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use vitrum::Model;
use vitrum::rk4::{IntervalOde, Rk4, Rk4Work, Trace};
use vitrum::tube::ode::{TubeLayout, TubeOde};
use vitrum::tube::packed::{pack, packed_len};
use vitrum::tube::tightening::{RowMargins, Tightening};
use vitrum_models::YoubotGlass;

vitrum::model! {
    model TorqueArm {
        coordinates q[2];
        inputs tau[2];
        disturbance w[2] on torque;
        parameter g = 9.81, m1 = 1.3, m2 = 0.7, l1 = 0.5, l2 = 0.4;
        gravity = -g * ez;
        let S1 = rot_x(q[0]);
        let S2 = S1 * rot_x(q[1]);
        body elbow { mass: m1, position: l1 * (S1 * ey) }
        body tip { mass: m2, position: l1 * (S1 * ey) + l2 * (S2 * ey) }
    }
}

/// A random tube point (x, p), weights k̄, scales d, Q_w and Ω for model M.
struct Case {
    x: Vec<f64>,
    p: Vec<f64>,
    kbar: Vec<f64>,
    d: Vec<f64>,
    qw: Vec<f64>,
    omega: Vec<f64>,
}

fn spd(r: &mut ChaCha8Rng, n: usize, floor: f64) -> DMatrix<f64> {
    let l = DMatrix::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    &l * l.transpose() + DMatrix::identity(n, n) * floor
}

fn case<M: Model>(m: &M, r: &mut ChaCha8Rng) -> Case {
    let (n, nq, nw) = (m.ns(), m.nq(), m.nw());
    let mut x: Vec<f64> = (0..n).map(|_| r.random_range(-1.5..1.5)).collect();
    let q = spd(r, n, 0.1);
    let mut packed = vec![0.0; packed_len(n)];
    pack(n, q.as_slice(), &mut packed);
    x.extend(packed);
    let mut p: Vec<f64> = (0..nq + nq * n)
        .map(|_| r.random_range(-2.0..2.0))
        .collect();
    p.push(r.random_range(0.5..2.0));
    p.push(r.random_range(0.5..2.0));
    let nx = n + packed_len(n);
    Case {
        kbar: (0..nx).map(|_| r.random_range(-1.0..1.0)).collect(),
        d: (0..n).map(|_| r.random_range(0.2..2.0)).collect(),
        qw: spd(r, nw, 0.05).as_slice().to_vec(),
        omega: spd(r, n, 0.0).as_slice().to_vec(),
        x,
        p,
    }
}

fn ode<'m, M: Model>(m: &'m M, c: &Case) -> TubeOde<'m, M> {
    let mut ode = TubeOde::new(m, &c.qw, &c.d);
    ode.set_omega(&c.omega);
    ode
}

fn rate<M: Model>(m: &M, c: &Case, x: &[f64], p: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; x.len()];
    ode(m, c).rate(x, p, &mut out);
    out
}

fn rate_is_the_unscaled_tube_ode<M: Model>(m: &M, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..5 {
        let c = case(m, &mut r);
        let (n, nq, nw) = (m.ns(), m.nq(), m.nw());
        let (q, w0) = (&c.x[..n], vec![0.0; nw]);
        let mut buf = vec![0.0; n * n];
        m.jac_s(q, &w0, &mut buf);
        let a = DMatrix::from_row_slice(n, n, &buf);
        let mut bb = vec![0.0; n * nw];
        m.jac_w(q, &w0, &mut bb);
        let b = DMatrix::from_row_slice(n, nw, &bb);
        let g = DMatrix::from_fn(n, nq, |i, j| f64::from(i == n - nq + j));
        let dm = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&c.d));
        let kt = DMatrix::from_row_slice(nq, n, &c.p[nq..nq + nq * n]);
        let k = &kt * dm.clone().try_inverse().unwrap();
        let mut full = vec![0.0; n * n];
        vitrum::tube::packed::unpack(n, &c.x[n..], &mut full);
        let qs = &dm * DMatrix::from_row_slice(n, n, &full) * &dm;
        let (lam, kap) = (c.p[nq + nq * n], c.p[nq + nq * n + 1]);
        let qw = DMatrix::from_row_slice(nw, nw, &c.qw);
        let omega = DMatrix::from_row_slice(n, n, &c.omega);
        let acl = &a + &g * &k;
        let qdot = &acl * &qs
            + &qs * acl.transpose()
            + &qs * (lam + kap)
            + &b * qw * b.transpose() / lam
            + omega / kap;
        let expected = dm.clone().try_inverse().unwrap() * qdot * dm.try_inverse().unwrap();
        let got = rate(m, &c, &c.x, &c.p);
        let mut fq = vec![0.0; n];
        m.dynamics(q, &w0, &mut fq);
        for i in 0..n {
            let v = if i >= n - nq { c.p[i - (n - nq)] } else { 0.0 };
            assert!(close(got[i], fq[i] + v, 1e-14), "q̇[{i}]");
        }
        let mut packed = vec![0.0; packed_len(n)];
        pack(n, expected.transpose().as_slice(), &mut packed);
        for (k, (g, e)) in got[n..].iter().zip(&packed).enumerate() {
            assert!(close(*g, *e, 1e-11), "Q̃̇ entry {k}: {g} vs {e}");
        }
    }
}

/// The directions of all of (x, p): column c of (x, p)'s identity, as a
/// function value of the combined vector.
fn split<'z, M: Model>(m: &M, z: &'z [f64]) -> (&'z [f64], &'z [f64]) {
    z.split_at(m.ns() + packed_len(m.ns()))
}

fn tangents_and_adjoint_match_differences<M: Model>(m: &M, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..3 {
        let c = case(m, &mut r);
        let (nx, np) = (c.x.len(), c.p.len());
        let nc = nx + np + 1;
        let mut s = vec![0.0; nx * nc];
        for i in 0..nx {
            s[i * nc + i] = 1.0;
        }
        let mut tan = vec![0.0; nx * nc];
        let mut o = ode(m, &c);
        o.tangents(&c.x, &c.p, &s, nc, &mut tan);
        let z: Vec<f64> = c.x.iter().chain(&c.p).copied().collect();
        let f = |z: &[f64]| {
            let (x, p) = split(m, z);
            rate(m, &c, x, p)
        };
        assert_columns_match("∂F/∂z", &tan, nc, nx + np, f, &z, |_| 1e-5, 1e-6);
        assert!(
            (0..nx).all(|i| tan[i * nc + nc - 1] == 0.0),
            "a zero direction"
        );
        let (mut gx, mut gp) = (vec![0.0; nx], vec![0.0; np]);
        o.adjoint(&c.x, &c.p, &c.kbar, &mut gx, &mut gp);
        for col in 0..nx + np {
            let jt: f64 = (0..nx).map(|i| c.kbar[i] * tan[i * nc + col]).sum();
            let g = if col < nx { gx[col] } else { gp[col - nx] };
            assert!(close(g, jt, 1e-12), "(Jᵀk̄)[{col}]: {g} vs {jt}");
        }
    }
}

fn weighted_hessian_matches_differences_of_the_adjoint<M: Model>(m: &M, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..3 {
        let c = case(m, &mut r);
        let (nx, np) = (c.x.len(), c.p.len());
        let nt = nx + np;
        let mut h = vec![0.0; nt * nt];
        ode(m, &c).weighted_hessian(&c.x, &c.p, &c.kbar, &mut h);
        let z: Vec<f64> = c.x.iter().chain(&c.p).copied().collect();
        let grad = |z: &[f64]| {
            let (x, p) = split(m, z);
            let (mut gx, mut gp) = (vec![0.0; nx], vec![0.0; np]);
            ode(m, &c).adjoint(x, p, &c.kbar, &mut gx, &mut gp);
            gx.extend(gp);
            gx
        };
        assert_columns_match("∇²ψ", &h, nt, nt, grad, &z, |_| 1e-5, 1e-6);
    }
}

#[test]
fn youbot_rate_is_the_unscaled_tube_ode() {
    rate_is_the_unscaled_tube_ode(&YoubotGlass::default(), 1);
}

#[test]
fn torque_disturbance_rate_is_the_unscaled_tube_ode() {
    rate_is_the_unscaled_tube_ode(&TorqueArm::default(), 2);
}

#[test]
fn youbot_tangents_and_adjoint_match_differences() {
    tangents_and_adjoint_match_differences(&YoubotGlass::default(), 3);
}

#[test]
fn torque_disturbance_tangents_and_adjoint_match_differences() {
    tangents_and_adjoint_match_differences(&TorqueArm::default(), 4);
}

#[test]
fn youbot_weighted_hessian_matches_differences_of_the_adjoint() {
    weighted_hessian_matches_differences_of_the_adjoint(&YoubotGlass::default(), 5);
}

#[test]
fn torque_disturbance_weighted_hessian_matches_differences_of_the_adjoint() {
    weighted_hessian_matches_differences_of_the_adjoint(&TorqueArm::default(), 6);
}

fn tightening<'m, M: Model>(m: &'m M, c: &Case) -> Tightening<'m, M> {
    let input = vec![(-20.0, 20.0); m.nq()];
    let mut state = vec![(-3.0, 3.0); m.ns()];
    state[m.nq()] = (f64::NEG_INFINITY, 4.0);
    state[m.nq() + 1] = (f64::NEG_INFINITY, f64::INFINITY);
    let scale = vec![1.0 / 45e3; m.piece_names().len()];
    let mut t = Tightening::new(m, &c.d, &input, &state, &scale);
    t.set_margins(&RowMargins {
        pieces: vec![100.0; m.piece_names().len()],
        states: vec![1e-3; m.ns()],
    });
    t
}

fn tightening_derivatives_match_differences<M: Model>(m: &M, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..3 {
        let c = case(m, &mut r);
        let t = tightening(m, &c);
        let (nx, np) = (c.x.len(), c.p.len());
        let nt = nx + np;
        let nr = t.rows().len();
        let z: Vec<f64> = c.x.iter().chain(&c.p).copied().collect();
        let values = |z: &[f64]| {
            let (x, p) = split(m, z);
            let mut v = vec![0.0; nr];
            t.evaluate(0..nr, x, p, &mut v, None);
            v
        };
        let grads = |z: &[f64]| {
            let (x, p) = split(m, z);
            let mut v = vec![0.0; nr];
            let mut g = vec![0.0; nr * nt];
            t.evaluate(0..nr, x, p, &mut v, Some(&mut g));
            g
        };
        let g = grads(&z);
        assert_columns_match("∂g/∂z", &g, nt, nt, values, &z, |_| 1e-6, 1e-6);
        let mu: Vec<f64> = (0..nr).map(|_| r.random_range(0.0..1.0)).collect();
        let mut h = vec![0.0; nt * nt];
        t.weighted_hessian(0..nr, &c.x, &c.p, &mu, &mut h);
        let weighted = |z: &[f64]| {
            let g = grads(z);
            (0..nt)
                .map(|col| (0..nr).map(|row| mu[row] * g[row * nt + col]).sum())
                .collect::<Vec<f64>>()
        };
        assert_columns_match("Σμ∇²g", &h, nt, nt, weighted, &z, |_| 1e-5, 1e-6);
    }
}

#[test]
fn youbot_tightening_derivatives_match_differences() {
    tightening_derivatives_match_differences(&YoubotGlass::default(), 7);
}

/// The end of an RK4 interval of the tube ODE as a function of (x₀, p, T).
fn tube_interval_end<M: Model>(
    m: &M,
    c: &Case,
    rk4: &Rk4,
    z: &[f64],
    sens: Option<&mut [f64]>,
    work: &mut Rk4Work,
) -> Vec<f64> {
    let (nx, np) = (c.x.len(), c.p.len());
    let mut o = ode(m, c);
    let mut end = vec![0.0; nx];
    rk4.integrate(
        &mut o,
        &z[..nx],
        &z[nx..nx + np],
        z[nx + np],
        &mut end,
        sens,
        work,
        |_, _, _| {},
    );
    end
}

#[test]
fn youbot_tube_interval_sensitivities_and_hessian_match_differences() {
    let m = YoubotGlass::default();
    let mut r = rng(8);
    let mut c = case(&m, &mut r);
    // A tube of realistic size, near rest, with moderate gains, keeps the
    // end state O(1) so that differences are accurate.
    c.x[3..9].iter_mut().for_each(|v| *v *= 0.1);
    c.x[9..].iter_mut().for_each(|v| *v *= 0.01);
    c.d.fill(1.0);
    let l = TubeLayout::of(&m);
    c.p[l.gain(0, 0)..l.lambda()]
        .iter_mut()
        .for_each(|v| *v *= 0.1);
    let (nx, np) = (c.x.len(), c.p.len());
    let nc = nx + np + 1;
    let rk4 = Rk4 { steps: 3, h: 0.01 };
    let mut work = Rk4Work::with_dims(nx, np);
    let z: Vec<f64> = c.x.iter().chain(&c.p).copied().chain([0.8]).collect();
    let mut sens = vec![0.0; nx * nc];
    work.record = true;
    tube_interval_end(&m, &c, &rk4, &z, Some(&mut sens), &mut work);
    let mut trace = Trace::default();
    work.swap_trace(&mut trace);
    work.record = false;
    let end = |z: &[f64]| tube_interval_end(&m, &c, &rk4, z, None, &mut Rk4Work::with_dims(nx, np));
    assert_columns_match("S", &sens, nc, nc, end, &z, |_| 1e-6, 1e-6);
    let lambda: Vec<f64> = (0..nx).map(|_| r.random_range(-1.0..1.0)).collect();
    let mut h = vec![0.0; nc * nc];
    let mut o = ode(&m, &c);
    rk4.integrated_hessian(&mut o, &c.p, 0.8, &lambda, &trace, |_, _| None, &mut h);
    let grad = |z: &[f64]| {
        let mut s = vec![0.0; nx * nc];
        tube_interval_end(
            &m,
            &c,
            &rk4,
            z,
            Some(&mut s),
            &mut Rk4Work::with_dims(nx, np),
        );
        (0..nc)
            .map(|col| (0..nx).map(|i| lambda[i] * s[i * nc + col]).sum())
            .collect::<Vec<f64>>()
    };
    assert_columns_match("∇²(λᵀx_end)", &h, nc, nc, grad, &z, |_| 1e-5, 1e-6);
}

#[test]
fn tightening_stays_finite_where_the_tube_is_not_positive_definite() {
    let m = YoubotGlass::default();
    let mut c = case(&m, &mut rng(9));
    // Q̃ = 0 except one negative diagonal entry, and a zero gain row: every
    // square root's argument is ≤ 0.
    let n = YoubotGlass::NS;
    c.x[n..].fill(0.0);
    c.x[n + vitrum::tube::packed::packed_index(n, 4, 4)] = -1e-3;
    let l = TubeLayout::of(&m);
    c.p[l.gain(0, 0)..l.gain(1, 0)].fill(0.0);
    let t = tightening(&m, &c);
    let (nr, nt) = (t.rows().len(), c.x.len() + c.p.len());
    let (mut v, mut g, mut h) = (vec![0.0; nr], vec![0.0; nr * nt], vec![0.0; nt * nt]);
    t.evaluate(0..nr, &c.x, &c.p, &mut v, Some(&mut g));
    t.weighted_hessian(0..nr, &c.x, &c.p, &vec![1.0; nr], &mut h);
    assert!(v.iter().chain(&g).chain(&h).all(|x| x.is_finite()));
}
