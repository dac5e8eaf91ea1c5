//! The key-value metadata every study file carries, enough to reproduce any row.

use crate::sampling::philox::fnv1a64;
use crate::scenario::study::SamplingDesign;

/// What identifies a study and how it was computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// The resolved scenario (after `--instances`), TOML.
    pub scenario: String,
    pub seed: u64,
    pub design: SamplingDesign,
    pub instances: u64,
    /// Time step, s.
    pub dt: f64,
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// `"f64"` or `"f32"`.
    pub precision: String,
    /// The GPU adapter, driver, wgpu version and shader hash ([`DEVICE_KEYS`]); empty on the CPU.
    pub device: Vec<(String, String)>,
}

/// The keys a GPU run adds to the metadata.
pub const DEVICE_KEYS: [&str; 4] = [
    "drumdrive.adapter",
    "drumdrive.driver",
    "drumdrive.wgpu_version",
    "drumdrive.shader_hash",
];

/// The random-number generator named in the metadata.
pub const RNG: &str = "philox4x32-10 keyed by (seed, fnv1a64(path)), counter = instance";

impl Provenance {
    /// `drumdrive.study_id`: FNV-1a 64 of the resolved scenario, seed, design and count, hex.
    /// Parts of one study share it; `summarize` refuses parts that do not.
    pub fn study_id(&self) -> String {
        let key = format!(
            "{}\u{0}{}\u{0}{}\u{0}{}",
            self.scenario,
            self.seed,
            self.design_name(),
            self.instances
        );
        format!("{:016x}", fnv1a64(key.as_bytes()))
    }

    fn design_name(&self) -> &'static str {
        match self.design {
            SamplingDesign::Random => "random",
            SamplingDesign::Lhs => "lhs",
        }
    }

    /// The metadata of a file holding shard `shard` (`"K/N"`, or `"all"` for summaries).
    pub fn metadata(&self, shard: &str) -> Vec<(String, String)> {
        let kv = |k: &str, v: String| (format!("drumdrive.{k}"), v);
        vec![
            kv("scenario", self.scenario.clone()),
            kv("version", env!("CARGO_PKG_VERSION").to_string()),
            kv("git_commit", env!("DRUMDRIVE_GIT_COMMIT").to_string()),
            kv("backend", self.backend.clone()),
            kv("precision", self.precision.clone()),
            kv("dt_s", format!("{:e}", self.dt)),
            kv("seed", self.seed.to_string()),
            kv("design", self.design_name().to_string()),
            kv("instances", self.instances.to_string()),
            kv("rng", RNG.to_string()),
            kv("shard", shard.to_string()),
            kv("study_id", self.study_id()),
        ]
        .into_iter()
        .chain(self.device.iter().cloned())
        .collect()
    }
}
