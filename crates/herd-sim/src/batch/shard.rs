//! `--shard K/N`: deterministic slices of a batch for a job array (`docs/cluster.md`). Run
//! `i` (batch order) belongs to slice `i mod N`, so the slices are disjoint, their union is
//! the batch, and every slice gets runs from all over the sweep.

use super::{BatchPlan, BatchRun};
use std::fmt;
use std::str::FromStr;

/// `--shard K/N`: slice `index` of `count` deterministic slices (run `i` belongs to slice
/// `i mod count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, 0 ≤ K < N (e.g. `SLURM_ARRAY_TASK_ID`).
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

/// A `--shard` value that is not `K/N` with 0 ≤ K < N.
#[derive(Debug, thiserror::Error)]
#[error("shard `{value}`: {message} (expected K/N with 0 <= K < N, e.g. 0/4)")]
pub struct ShardParseError {
    value: String,
    message: &'static str,
}

impl FromStr for Shard {
    type Err = ShardParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |message| ShardParseError { value: s.to_owned(), message };
        let (k, n) = s.split_once('/').ok_or_else(|| err("no `/`"))?;
        let index: usize = k.trim().parse().map_err(|_| err("K is not a whole number"))?;
        let count: usize = n.trim().parse().map_err(|_| err("N is not a whole number"))?;
        if count == 0 {
            return Err(err("N must be at least 1"));
        }
        if index >= count {
            return Err(err("K must be below N"));
        }
        Ok(Self { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Whether run number `index` (0-based, batch order) belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

impl BatchPlan {
    /// The runs of `shard` (all runs without one), in batch order.
    pub fn selected(&self, shard: Option<Shard>) -> impl Iterator<Item = &BatchRun> {
        self.runs.iter().filter(move |r| shard.is_none_or(|s| s.contains(r.index)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!("1/3".parse::<Shard>().unwrap(), Shard { index: 1, count: 3 });
        assert_eq!(Shard { index: 1, count: 3 }.to_string(), "1/3");
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let shards: Vec<Shard> = (0..3).map(|k| Shard { index: k, count: 3 }).collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
        }
    }
}
