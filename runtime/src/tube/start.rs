//! A start of the zero-order scheme from an earlier robust solution: its
//! tube's centre at the nodes, its law and its final time.
//!
//! The scheme then begins where that solution ended: the law's tube is
//! integrated again under the *current* settings (so a solution for a
//! smaller Q_w tightens the first solve by the tube the larger Q_w needs),
//! and the first nominal solve is tightened by its backoffs and warm-started
//! from its centre. On the problem it was solved for, the scheme ends after
//! one iteration.

use super::propagate::IntervalFeedback;
use crate::ocp::check;
use crate::ocp::{Guess, OcpSpec, SpecError};

/// An earlier robust solution as a start of
/// [`solve_zero_order`](super::zero_order::solve_zero_order).
#[derive(Clone, Debug, PartialEq)]
pub struct RobustGuess {
    centre: Guess,
    law: Vec<IntervalFeedback>,
}

impl RobustGuess {
    /// A start for `spec` with `ns` states and `nq` controls: the tube's
    /// centre at the N + 1 nodes (`nodes[k].q`, as in `robust.json`), the
    /// law of the N intervals (`intervals[k].v_ref`, `intervals[k].K`, NQ × NS
    /// row-major) and T. Checks every length and value; an error names the
    /// field as `robust.json` does.
    pub fn new(
        spec: &OcpSpec,
        (ns, nq): (usize, usize),
        centres: Vec<Vec<f64>>,
        law: Vec<IntervalFeedback>,
        time: f64,
    ) -> Result<RobustGuess, SpecError> {
        let v = law.iter().map(|interval| interval.v_ref.clone()).collect();
        let centre = Guess::unchecked(centres, v, time);
        let guess = RobustGuess { centre, law };
        guess.fits(spec, (ns, nq))?;
        Ok(guess)
    }

    /// `Ok` if the start fits `spec` with `ns` states and `nq` controls
    /// (as [`Self::new`] checks it); else the first problem.
    pub fn fits(&self, spec: &OcpSpec, (ns, nq): (usize, usize)) -> Result<(), SpecError> {
        let mut found: Vec<SpecError> = Vec::new();
        let centres = self.centre.s();
        if check::length(
            &mut found,
            "nodes",
            centres.len(),
            spec.intervals + 1,
            "nodes",
        ) {
            for (k, q) in centres.iter().enumerate() {
                let what = "entries (one per state component)";
                check::row(&mut found, &format!("nodes[{k}].q"), q, ns, what);
            }
        }
        let law = &self.law;
        if check::length(
            &mut found,
            "intervals",
            law.len(),
            spec.intervals,
            "intervals",
        ) {
            for (k, interval) in law.iter().enumerate() {
                let field = format!("intervals[{k}]");
                let what = "entries (one per control)";
                check::row(
                    &mut found,
                    &format!("{field}.v_ref"),
                    &interval.v_ref,
                    nq,
                    what,
                );
                let what = "entries (NQ × NS)";
                check::row(
                    &mut found,
                    &format!("{field}.K"),
                    &interval.gain,
                    nq * ns,
                    what,
                );
            }
        }
        SpecError::first(found)?;
        // Lengths and values are checked: what is left is T's bound.
        self.centre.fits(spec, ns, nq)
    }

    /// The centre's nodes, controls and T, a guess of the nominal OCP.
    pub fn centre(&self) -> &Guess {
        &self.centre
    }

    /// The law on each interval.
    pub fn law(&self) -> &[IntervalFeedback] {
        &self.law
    }
}
