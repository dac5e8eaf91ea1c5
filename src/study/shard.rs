//! A shard of a study: the instances `i mod N = K`, and the names of its part files.

/// Most shards a study may be split into (`--shard K/N`, `part-K-of-N.parquet`): far more
/// machines than a study is spread over, and `summarize` lists the missing parts of a split,
/// so N bounds what it holds and prints. A part name with a larger N is not one drumdrive
/// writes ([`Shard::from_file_name`] does not take it for a part).
pub const MAX_SHARDS: u64 = 10_000;

/// The instances `i` with `i mod n = k` (0 ≤ k < n ≤ [`MAX_SHARDS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// Shard `k` of `n`, if `0 ≤ k < n ≤ MAX_SHARDS`.
    pub fn new(k: u64, n: u64) -> Option<Shard> {
        (k < n && n <= MAX_SHARDS).then_some(Shard { k, n })
    }

    /// Parses `"K/N"`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: expected K/N with integers 0 ≤ K < N ≤ {MAX_SHARDS} (MAX_SHARDS)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(k, n).ok_or_else(bad)
    }

    /// This shard's instances of a study of `total`.
    pub fn instances(&self, total: u64) -> impl Iterator<Item = u64> {
        (self.k..total).step_by(self.n as usize)
    }

    /// `part-K-of-N.parquet`: the name of this shard's files in `instances/` and `spectra/`.
    pub fn file_name(&self) -> String {
        format!("part-{}-of-{}.parquet", self.k, self.n)
    }

    /// The shard whose [`Shard::file_name`] is exactly `name`; for any other name (not of the
    /// form, an alias such as `part-01-of-3.parquet`, K ≥ N) why it is none.
    pub fn from_file_name(name: &str) -> Result<Shard, String> {
        let form = || format!("`{name}` is not a part name: expected part-K-of-N.parquet with 0 ≤ K < N");
        let rest = name
            .strip_prefix("part-")
            .and_then(|r| r.strip_suffix(".parquet"))
            .ok_or_else(form)?;
        let (k, n) = rest.split_once("-of-").ok_or_else(form)?;
        let shard = Shard {
            k: k.parse().map_err(|_| form())?,
            n: n.parse().map_err(|_| form())?,
        };
        if shard.k >= shard.n {
            return Err(form());
        }
        if shard.n > MAX_SHARDS {
            return Err(format!(
                "`{name}` splits a study into {} shards, above MAX_SHARDS = {MAX_SHARDS}",
                shard.n
            ));
        }
        if shard.file_name() != name {
            return Err(format!(
                "`{name}` is an alias of `{}`: part names have no leading zeros or signs",
                shard.file_name()
            ));
        }
        Ok(shard)
    }

    /// `"K/N"`, as the metadata's `drumdrive.shard` holds it.
    pub fn text(&self) -> String {
        format!("{}/{}", self.k, self.n)
    }
}
