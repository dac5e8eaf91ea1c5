//! A shard of a study: the instances `i mod N = K`, and the names of its part files.

/// Most shards a study may be split into (`--shard K/N`, `part-K-of-N.parquet`): far more
/// machines than a study is spread over, and `summarize` lists the missing parts of a split,
/// so N bounds what it holds and prints. A part name with a larger N is not one drumdrive
/// writes ([`Shard::from_file_name`] does not take it for a part).
pub const MAX_SHARDS: u64 = 10_000;

/// The environment variables that number an array task, in the order they are read.
pub const TASK_VARIABLES: [&str; 2] = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"];

/// The environment variable of the shard count when `--shards` is not given.
pub const SHARDS_VARIABLE: &str = "DRUMDRIVE_SHARDS";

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

    /// The shard of a scheduler's array task (`--shard auto`, issue 15 item 1): K is the task
    /// index as it is, from `SLURM_ARRAY_TASK_ID` (a Slurm job array) or else
    /// `JOB_COMPLETION_INDEX` (a Kubernetes Indexed Job); N is `shards` (`--shards N`) or
    /// else `DRUMDRIVE_SHARDS`, always given, never the array's size, so that resubmitting
    /// only some tasks (`sbatch --array=3,6`) redoes exactly those shards of N. `env` reads
    /// a variable.
    pub fn from_scheduler(shards: Option<u64>, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let n = match shards {
            Some(n) => n,
            None => match env(SHARDS_VARIABLE) {
                Some(text) => text
                    .trim()
                    .parse()
                    .map_err(|_| format!("{SHARDS_VARIABLE} = {text:?} is not a whole number of shards"))?,
                None => {
                    return Err(format!(
                        "--shard auto needs the number of shards: --shards N or {SHARDS_VARIABLE}=N \
                         (the array's size is not read, so that resubmitted tasks redo the same \
                         shards of N)"
                    ))
                }
            },
        };
        let Some((variable, text)) = TASK_VARIABLES.iter().find_map(|v| env(v).map(|t| (*v, t))) else {
            return Err(format!(
                "--shard auto: neither {} is set, so this is no array task; run it as a task of a \
                 Slurm job array or a Kubernetes Indexed Job, or give --shard K/N",
                TASK_VARIABLES.join(" nor ")
            ));
        };
        let k: u64 = text
            .trim()
            .parse()
            .map_err(|_| format!("{variable} = {text:?} is not a task index (a whole number)"))?;
        Shard::new(k, n).ok_or_else(|| {
            if n == 0 || n > MAX_SHARDS {
                format!("{n} shards: allowed 1 ≤ N ≤ {MAX_SHARDS} (MAX_SHARDS)")
            } else {
                format!(
                    "{variable} = {k} is not below the {n} shards: the array's task indices must be \
                     0 … {} (sbatch --array=0-{})",
                    n - 1,
                    n - 1
                )
            }
        })
    }

    /// `"K/N"`, as the metadata's `drumdrive.shard` holds it.
    pub fn text(&self) -> String {
        format!("{}/{}", self.k, self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(vars: &'static [(&'static str, &'static str)]) -> impl Fn(&str) -> Option<String> {
        move |name| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    }

    #[test]
    fn the_task_index_is_k_and_n_is_given() {
        assert_eq!(
            Shard::from_scheduler(Some(8), &env(&[("SLURM_ARRAY_TASK_ID", "3")])),
            Ok(Shard { k: 3, n: 8 })
        );
        assert_eq!(
            Shard::from_scheduler(None, &env(&[("JOB_COMPLETION_INDEX", "0"), ("DRUMDRIVE_SHARDS", "2")])),
            Ok(Shard { k: 0, n: 2 })
        );
        // Slurm's variable is read first; --shards wins over the variable.
        assert_eq!(
            Shard::from_scheduler(
                Some(5),
                &env(&[
                    ("SLURM_ARRAY_TASK_ID", "4"),
                    ("JOB_COMPLETION_INDEX", "1"),
                    ("DRUMDRIVE_SHARDS", "2")
                ])
            ),
            Ok(Shard { k: 4, n: 5 })
        );
    }

    #[test]
    fn what_cannot_be_a_shard_says_which_variables_it_read() {
        let e = Shard::from_scheduler(Some(4), &env(&[])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX"), "{e}");
        let e = Shard::from_scheduler(None, &env(&[("SLURM_ARRAY_TASK_ID", "1")])).unwrap_err();
        assert!(e.contains("--shards N or DRUMDRIVE_SHARDS=N"), "{e}");
        let e = Shard::from_scheduler(Some(4), &env(&[("SLURM_ARRAY_TASK_ID", "4")])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID = 4 is not below the 4 shards"), "{e}");
        let e = Shard::from_scheduler(Some(4), &env(&[("JOB_COMPLETION_INDEX", "x")])).unwrap_err();
        assert!(e.contains("JOB_COMPLETION_INDEX = \"x\" is not a task index"), "{e}");
        let e = Shard::from_scheduler(
            None,
            &env(&[("SLURM_ARRAY_TASK_ID", "1"), ("DRUMDRIVE_SHARDS", "many")]),
        )
        .unwrap_err();
        assert!(e.contains("DRUMDRIVE_SHARDS = \"many\""), "{e}");
        let e = Shard::from_scheduler(Some(0), &env(&[("SLURM_ARRAY_TASK_ID", "0")])).unwrap_err();
        assert!(e.contains("allowed 1 ≤ N"), "{e}");
    }
}
