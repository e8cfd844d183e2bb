//! `--shard I/N`: the I-th of N contiguous, disjoint ranges of a campaign's
//! runs, so that any scheduler (a Slurm job array, a Kubernetes indexed
//! Job, GNU parallel) can run one campaign on many machines
//! (docs/scale.md).
//!
//! A campaign of P sweep points (1 without a sweep) × R runs numbers its
//! runs g = p·R + k (run k of point p); shard I of N runs
//! g ∈ [⌊(I−1)·P·R/N⌋, ⌊I·P·R/N⌋).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// Shard `index` (from 1) of `count`; in files as `"I/N"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub struct Shard {
    /// I, 1 ≤ I ≤ N.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// The whole campaign: shard 1 of 1.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Its range of `total` numbered runs.
    pub fn range(self, total: usize) -> Range<usize> {
        let at = |i: usize| (i as u128 * total as u128 / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }

    /// Its runs of a campaign of `points` × `runs`: for each point it
    /// touches, the point and the range of its runs k.
    pub fn pieces(self, points: usize, runs: usize) -> Vec<(usize, Range<usize>)> {
        let all = self.range(points * runs);
        if all.is_empty() {
            return Vec::new();
        }
        (all.start / runs..=(all.end - 1) / runs)
            .map(|p| {
                let from = all.start.max(p * runs) - p * runs;
                let to = all.end.min((p + 1) * runs) - p * runs;
                (p, from..to)
            })
            .collect()
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not I/N (as 2/8: the second of eight shards)"))?;
        let number = |x: &str| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{x}` in `{s}` is not a whole number"))
        };
        let (index, count) = (number(i)?, number(n)?);
        if index == 0 || index > count {
            return Err(format!(
                "shard {index} of {count}: shards count from 1 to N (1/{count} … {count}/{count})"
            ));
        }
        Ok(Shard { index, count })
    }
}

impl TryFrom<String> for Shard {
    type Error = String;

    fn try_from(s: String) -> Result<Shard, String> {
        s.parse()
    }
}

impl From<Shard> for String {
    fn from(s: Shard) -> String {
        s.to_string()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_runs_into_contiguous_disjoint_ranges() {
        for total in [0, 1, 5, 7, 200] {
            for count in 1..=9 {
                let ranges: Vec<Range<usize>> = (1..=count)
                    .map(|index| Shard { index, count }.range(total))
                    .collect();
                assert_eq!(ranges[0].start, 0);
                assert_eq!(ranges[count - 1].end, total);
                for pair in ranges.windows(2) {
                    assert_eq!(pair[0].end, pair[1].start);
                }
                // Balanced: sizes differ by at most one.
                let sizes = ranges.iter().map(ExactSizeIterator::len);
                assert!(sizes.clone().max().unwrap() - sizes.min().unwrap() <= 1);
            }
        }
    }

    #[test]
    fn a_shard_of_a_sweep_gets_its_runs_of_each_point() {
        // 3 points × 4 runs = 12, shard 2 of 3: g ∈ [4, 8), all of point 1.
        assert_eq!(Shard { index: 2, count: 3 }.pieces(3, 4), [(1, 0..4)]);
        // Shard 2 of 5: g ∈ [2, 4) ∪ … = [⌊12/5⌋, ⌊24/5⌋) = [2, 4).
        assert_eq!(Shard { index: 2, count: 5 }.pieces(3, 4), [(0, 2..4)]);
        // Shard 2 of 2: g ∈ [6, 12).
        assert_eq!(
            Shard { index: 2, count: 2 }.pieces(3, 4),
            [(1, 2..4), (2, 0..4)]
        );
        assert_eq!(
            Shard {
                index: 3,
                count: 20
            }
            .pieces(1, 2),
            []
        );
    }

    #[test]
    fn shards_parse_as_i_of_n() {
        assert_eq!("3/8".parse(), Ok(Shard { index: 3, count: 8 }));
        assert_eq!(Shard { index: 3, count: 8 }.to_string(), "3/8");
        let err = |s: &str| s.parse::<Shard>().unwrap_err();
        assert_eq!(
            err("0/8"),
            "shard 0 of 8: shards count from 1 to N (1/8 … 8/8)"
        );
        assert!(err("9/8").starts_with("shard 9 of 8"));
        assert!(err("3").contains("is not I/N"));
        assert_eq!(err("3/x"), "`x` in `3/x` is not a whole number");
    }
}
