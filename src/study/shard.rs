//! A shard of a study: the instances `i mod N = K`, and the names of its part files.

/// The instances `i` with `i mod n = k` (0 ≤ k < n).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// Parses `"K/N"`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: expected K/N with integers 0 ≤ K < N");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// This shard's instances of a study of `total`.
    pub fn instances(&self, total: u64) -> impl Iterator<Item = u64> {
        (self.k..total).step_by(self.n as usize)
    }

    /// `part-K-of-N.parquet`: the name of this shard's files in `instances/` and `spectra/`.
    pub fn file_name(&self) -> String {
        format!("part-{}-of-{}.parquet", self.k, self.n)
    }

    /// The shard a [`Shard::file_name`] names; `None` for any other name.
    pub fn from_file_name(name: &str) -> Option<Shard> {
        let rest = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
        let (k, n) = rest.split_once("-of-")?;
        Some(Shard {
            k: k.parse().ok()?,
            n: n.parse().ok()?,
        })
    }

    /// `"K/N"`, as the metadata's `drumdrive.shard` holds it.
    pub fn text(&self) -> String {
        format!("{}/{}", self.k, self.n)
    }
}
