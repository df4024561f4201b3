//! Shards: cell `k` of the plan (0-based, plan order) belongs to shard `k mod N`, so every
//! shard gets cells from the whole grid and a shard's cells do not depend on how far the
//! others have come.

use ivf_results::{Error, Result};
use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, `0..count`.
    pub index: usize,
    /// How many.
    pub count: usize,
}

/// Most shards (a SLURM array's size is bounded lower by most clusters).
pub const MAX_SHARDS: usize = 1_000_000;

impl Shard {
    /// The whole plan.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether cell `k` of the plan belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// The shard cell `k` belongs to among `count`.
    pub fn of(k: usize, count: usize) -> usize {
        k % count
    }
}

impl FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = |why: &str| {
            Error::input(format!(
                "--shard {s}: expected I/N with 0 <= I < N <= {MAX_SHARDS} ({why})"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let index: usize = i.trim().parse().map_err(|_| bad("I is not a count"))?;
        let count: usize = n.trim().parse().map_err(|_| bad("N is not a count"))?;
        if count == 0 || count > MAX_SHARDS {
            return Err(bad("N out of range"));
        }
        if index >= count {
            return Err(bad("I must be below N; shards count from 0"));
        }
        Ok(Shard { index, count })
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
    fn shards_parse_and_partition_the_cells() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s, Shard { index: 2, count: 3 });
        assert_eq!(s.to_string(), "2/3");
        for bad in ["3/3", "0/0", "1", "a/2", "-1/2", "1/-2", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains(&format!("--shard {bad}:")), "{e}");
        }
        // Every cell in exactly one shard.
        for k in 0..20 {
            let owners = (0..3)
                .filter(|&i| Shard { index: i, count: 3 }.owns(k))
                .count();
            assert_eq!(owners, 1);
            assert!(Shard {
                index: Shard::of(k, 3),
                count: 3
            }
            .owns(k));
        }
    }
}
