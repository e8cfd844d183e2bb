//! The zero-order scheme from several guesses of T, in parallel: the
//! robust problem has the nominal OCP's local minima, and each start is a
//! whole scheme (its tubes are different, so the bounder's work is not
//! shared).

use super::zero_order::ZeroOrderSettings;
use super::zero_order::{ZeroOrder, ZeroOrderStatus, solve_zero_order};
use crate::Model;
use crate::ocp::OcpSpec;
use rayon::prelude::*;

/// The schemes from every initial time of `times` (`spec.initial_time`
/// replaced), in their order, and the index of the best: the solved one of
/// lowest T (the first of equals; `None` if none is solved). Deterministic:
/// each start depends on its time alone, whatever the threads.
pub fn solve_zero_order_multistart<M: Model + Sync>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    times: &[f64],
) -> (Vec<ZeroOrder>, Option<usize>) {
    let results: Vec<ZeroOrder> = times
        .par_iter()
        .map(|&t| {
            let start = OcpSpec {
                initial_time: t,
                ..spec.clone()
            };
            solve_zero_order(model, &start, settings, None, |_| {})
        })
        .collect();
    let best = (results.iter().enumerate())
        .filter(|(_, r)| r.status == ZeroOrderStatus::Solved)
        .min_by(|(_, a), (_, b)| a.nominal.time.total_cmp(&b.nominal.time))
        .map(|(k, _)| k);
    (results, best)
}
