//! The starts of `vitrum nominal`'s multi-start: which ones (`--starts K`,
//! the scenario's `transcription.starts`, `--guess`) and how each ended.

use crate::report::{short, status_name};
use serde_json::{Value, json};
use vitrum::ocp::{Guess, MultiStart, OcpSpec, Start, spread_initial_times};

/// `--starts K`, K ≥ 1.
pub fn parse_starts(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(k) if k >= 1 => Ok(k),
        _ => Err(format!("`{text}` is not a number of starts (1, 2, …)")),
    }
}

/// The first `k` of: the warm start `guess` if given, then the scenario's
/// listed initial times if any, else [`spread_initial_times`] around
/// `spec.initial_time`. Without `k`, all of them if the scenario lists
/// starts, else the first (today's single solve).
pub fn chosen(
    k: Option<usize>,
    guess: Option<Guess>,
    listed: Option<&[f64]>,
    spec: &OcpSpec,
) -> Result<Vec<Start>, String> {
    let first = guess.map(Start::Guess);
    let k = k.unwrap_or(listed.map_or(1, |l| l.len() + usize::from(first.is_some())));
    let times = listed.map_or_else(
        || spread_initial_times(spec.initial_time, spec.time, k),
        <[f64]>::to_vec,
    );
    let mut starts: Vec<Start> = (first.into_iter())
        .chain(times.into_iter().map(Start::InitialTime))
        .collect();
    if starts.len() < k {
        let (lo, hi) = spec.time;
        return Err(match listed {
            Some(l) => format!(
                "--starts {k}: there are only {} starts (the scenario's transcription.starts{})",
                starts.len(),
                if starts.len() > l.len() {
                    " and --guess"
                } else {
                    ""
                }
            ),
            None => format!(
                "--starts {k}: bounds.time = [{lo}, {hi}] leaves room for {} initial time(s)",
                starts.len()
            ),
        });
    }
    starts.truncate(k);
    Ok(starts)
}

/// `nominal.json`'s `starts`: one entry per start, in order, with
/// `initial_time`, `guess` (whether it started from `--guess`), `status`,
/// `message` (null when solved), `T`, `iterations` and `solve_seconds`.
pub fn starts_json(result: &MultiStart) -> Value {
    let entries: Vec<Value> = (result.starts.iter())
        .map(|s| {
            json!({
                "initial_time": s.initial_time,
                "guess": s.from_guess,
                "status": status_name(s.status),
                "message": (!s.message.is_empty()).then_some(&s.message),
                "T": s.time,
                "iterations": s.iterations,
                "solve_seconds": s.solve_seconds,
            })
        })
        .collect();
    Value::Array(entries)
}

/// One line per start on stderr, the winner marked `*`.
pub fn print_starts(result: &MultiStart) {
    eprintln!(
        "{:>5}  {:>8}  {:<16}  {:>12}  {:>5}  {:>7}",
        "start", "T₀ (s)", "status", "T (s)", "iter", "s"
    );
    for (i, s) in result.starts.iter().enumerate() {
        let mark = if i == result.winner { "*" } else { " " };
        let from = if s.from_guess { " (--guess)" } else { "" };
        eprintln!(
            "{i:>4}{mark}  {:>8}  {:<16}  {:>12.9}  {:>5}  {:>7.3}{from}",
            short(s.initial_time),
            status_name(s.status),
            s.time,
            s.iterations,
            s.solve_seconds
        );
    }
}
