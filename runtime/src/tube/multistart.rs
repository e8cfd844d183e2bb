//! The zero-order scheme from several guesses of T, in parallel: the
//! robust problem has the nominal OCP's local minima, and each start is a
//! whole scheme (its tubes are different, so the bounder's work is not
//! shared).

use super::zero_order::ZeroOrderSettings;
use super::zero_order::{ZeroOrder, ZeroOrderStatus, check_problem, solve_checked};
use crate::Model;
use crate::ocp::{OcpSpec, SpecError};
use rayon::prelude::*;

/// The schemes from every initial time of `times` (`spec.initial_time`
/// replaced), in their order, and the index of the best: the solved one of
/// lowest T (the first of equals; `None` if none is solved). Deterministic:
/// each start depends on its time alone, whatever the threads. `Err` as
/// for [`solve_zero_order`](super::zero_order::solve_zero_order), or if a
/// time lies outside `spec.time`.
pub fn solve_zero_order_multistart<M: Model + Sync>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    times: &[f64],
) -> Result<(Vec<ZeroOrder>, Option<usize>), SpecError> {
    let starts: Vec<OcpSpec> = (times.iter())
        .map(|&t| OcpSpec {
            initial_time: t,
            ..spec.clone()
        })
        .collect();
    for start in &starts {
        check_problem(model, start, settings)?;
    }
    let results: Vec<ZeroOrder> = starts
        .par_iter()
        .map(|start| solve_checked(model, start, settings, None, |_| {}))
        .collect();
    let best = (results.iter().enumerate())
        .filter(|(_, r)| r.status == ZeroOrderStatus::Solved)
        .min_by(|(_, a), (_, b)| a.nominal.time.total_cmp(&b.nominal.time))
        .map(|(k, _)| k);
    Ok((results, best))
}
