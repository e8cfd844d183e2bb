//! The generated functions evaluated on interval boxes enclose every point
//! value inside the box (dense sampling), for boxes around the youBot's
//! operating range and across it.

mod common;

use common::{THETA, TORQUE, rng};
use rand::RngExt;
use vitrum::{Interval, Model};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;
const NW: usize = M::NW;

type Eval<S> = fn(&M, &[S], &[S], &mut [S]);

/// A random box: centre within the operating range, half-widths up to `radius`
/// (relative to each coordinate's range).
fn random_box(r: &mut impl RngExt, radius: f64) -> ([Interval; NS], [Interval; NW]) {
    let mut range = [(0.0, 0.0); NS + NW];
    for i in 0..3 {
        range[i] = THETA[i];
        range[3 + i] = (-3.0, 3.0);
        range[6 + i] = TORQUE[i];
        range[NS + i] = (-0.5, 0.5);
    }
    let iv: Vec<Interval> = range
        .iter()
        .map(|&(lo, hi)| {
            let c = r.random_range(lo..hi);
            let h = r.random_range(0.0..radius) * (hi - lo);
            Interval::new(c - h, c + h)
        })
        .collect();
    (iv[..NS].try_into().unwrap(), iv[NS..].try_into().unwrap())
}

fn sample(r: &mut impl RngExt, b: &[Interval]) -> Vec<f64> {
    b.iter()
        .map(|x| match r.random_range(0..8) {
            0 => x.lo(),
            1 => x.hi(),
            _ => r.random_range(x.lo()..=x.hi()),
        })
        .collect()
}

/// Checks `points` samples in each of `boxes` boxes; returns the number of
/// point evaluations.
fn check(
    name: &str,
    fi: Eval<Interval>,
    ff: Eval<f64>,
    n: usize,
    boxes: usize,
    points: usize,
    radius: f64,
) -> usize {
    let m = M::default();
    let mut r = rng(40 + n as u64);
    let mut enclosure = vec![Interval::point(0.0); n];
    let mut value = vec![0.0; n];
    for _ in 0..boxes {
        let (s, w) = random_box(&mut r, radius);
        fi(&m, &s, &w, &mut enclosure);
        for _ in 0..points {
            let (sp, wp) = (sample(&mut r, &s), sample(&mut r, &w));
            ff(&m, &sp, &wp, &mut value);
            for k in 0..n {
                assert!(
                    enclosure[k].contains(value[k]),
                    "{name}[{k}] = {} outside {:?} at s = {sp:?}, w = {wp:?} in box {s:?}",
                    value[k],
                    enclosure[k]
                );
            }
        }
    }
    boxes * points
}

#[test]
fn intervals_enclose_sampled_points() {
    let nz = NS + NW;
    let nh = M::HESSIAN_ROWS.len() * nz * nz;
    let nc = M::CONSTRAINTS.len();
    let mut total = 0;
    for radius in [0.002, 0.02, 0.1] {
        total += check("dynamics", M::dynamics, M::dynamics, NS, 100, 100, radius);
        total += check("jac_s", M::jac_s, M::jac_s, NS * NS, 100, 100, radius);
        total += check("hessians", M::hessians, M::hessians, nh, 100, 100, radius);
        total += check(
            "constraints",
            M::constraints,
            M::constraints,
            nc,
            100,
            100,
            radius,
        );
        total += check("measures", M::measures, M::measures, 2, 100, 100, radius);
        total += check(
            "constraint_hessians",
            M::constraint_hessians,
            M::constraint_hessians,
            nc * nz * nz,
            20,
            50,
            radius,
        );
    }
    assert!(total >= 100_000, "only {total} sampled points");
}
