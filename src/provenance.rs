//! The key-value metadata every output file carries, enough to reproduce any row: one
//! provenance for runs and studies.
//!
//! A run's files carry the scenario text, the version and commit, the backend and its
//! precision, the step, the backend's own keys (adapter, driver, shader hash on the GPU) and
//! the `compute_id` that hashes how the rows were integrated (backend, precision and those
//! keys). A study's files add the seed, design, instance count, random-number generator, the
//! shard and the `study_id` that hashes what the inputs are (resolved scenario, seed, design,
//! count). `summarize` refuses parts that differ in `study_id`, and in `compute_id` unless it
//! is allowed to mix.

use crate::backends::Backend;
use crate::sampling::philox::fnv1a64;
use crate::scenario::study::SamplingDesign;
use crate::scenario::Scenario;
use std::collections::BTreeMap;

/// How the rows were computed: the backend, its precision and its own keys.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputedBy {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// `"f64"` or `"f32"`.
    pub precision: String,
    /// The backend's own keys (adapter, driver, wgpu version, shader hash on the GPU; the
    /// math and the lane width on the CPU), sorted by key: the order a part's metadata gives
    /// them back in, so that a file rewritten from a part's metadata (`study --resume`,
    /// `summarize`) has the bytes of the file written at first.
    pub device: Vec<(String, String)>,
}

impl ComputedBy {
    /// What `backend` says of itself.
    pub fn of(backend: &dyn Backend) -> ComputedBy {
        let mut device = backend.provenance();
        device.sort();
        ComputedBy {
            backend: backend.name().to_string(),
            precision: backend.precision().name().to_string(),
            device,
        }
    }

    /// What a part's metadata says (for `summarize`): its backend, precision and every key
    /// the backend added (any key [`Provenance::metadata`] and the spectra do not write
    /// themselves); the CPU reference where it is silent.
    pub fn from_metadata(meta: &BTreeMap<String, String>) -> ComputedBy {
        let own = |k: &str| {
            OWN_KEYS.iter().any(|o| k.strip_prefix("drumdrive.") == Some(*o)) || k.starts_with("drumdrive.fatigue.")
        };
        ComputedBy {
            backend: meta.get("drumdrive.backend").cloned().unwrap_or_else(|| "cpu".into()),
            precision: meta.get("drumdrive.precision").cloned().unwrap_or_else(|| "f64".into()),
            device: meta
                .iter()
                .filter(|(k, _)| !own(k))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        }
    }

    /// `drumdrive.compute_id`: FNV-1a 64 (hex) of the backend, the precision and the backend's
    /// own keys sorted by key (adapter, driver, shader hash, wgpu version, a lane width where
    /// a backend writes one): how the rows were integrated. Equal ids, equal arithmetic.
    pub fn compute_id(&self) -> String {
        let mut device: Vec<&(String, String)> = self.device.iter().collect();
        device.sort();
        let mut key = format!("{}\u{0}{}", self.backend, self.precision);
        for (k, v) in device {
            key.push_str(&format!("\u{0}{k}={v}"));
        }
        format!("{:016x}", fnv1a64(key.as_bytes()))
    }
}

/// What identifies a study's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyKey {
    pub seed: u64,
    pub design: SamplingDesign,
    pub instances: u64,
}

/// What identifies a run or a study and how it was computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// The scenario text: as given for a run, resolved (after `--instances`) for a study.
    pub scenario: String,
    /// Time step, s.
    pub dt: f64,
    pub computed_by: ComputedBy,
    /// A study's seed, design and count; `None` for a plain run.
    pub study: Option<StudyKey>,
}

/// The keys (after `drumdrive.`) that [`Provenance::metadata`] and the Parquet writer
/// write themselves; every other key of a file comes from its backend.
const OWN_KEYS: [&str; 14] = [
    "scenario",
    "version",
    "git_commit",
    "backend",
    "precision",
    "compute_id",
    "dt_s",
    "seed",
    "design",
    "instances",
    "rng",
    "shard",
    "study_id",
    "schema_version",
];

/// The random-number generator named in the metadata.
pub const RNG: &str = "philox4x32-10 keyed by (seed, fnv1a64(path)), counter = instance";

impl Provenance {
    /// The provenance of `drumdrive run` of `scenario`.
    pub fn of_run(scenario: &Scenario, computed_by: ComputedBy) -> Provenance {
        Provenance {
            scenario: scenario.text().to_string(),
            dt: scenario.run().dt,
            computed_by,
            study: None,
        }
    }

    /// The provenance of the study of `scenario` (which has a `[study]` section).
    pub fn of_study(scenario: &Scenario, computed_by: ComputedBy) -> Provenance {
        let study = scenario.study().expect("a study scenario");
        Provenance {
            scenario: scenario.resolved_text(),
            dt: scenario.run().dt,
            computed_by,
            study: Some(StudyKey {
                seed: study.seed,
                design: study.design,
                instances: study.instances,
            }),
        }
    }

    /// `drumdrive.study_id`: FNV-1a 64 of the resolved scenario, seed, design and count, hex:
    /// what the inputs are, whatever computed them. Parts of one study share it; `summarize`
    /// refuses parts that do not. `None` for a run.
    pub fn study_id(&self) -> Option<String> {
        let s = self.study?;
        let key = format!(
            "{}\u{0}{}\u{0}{}\u{0}{}",
            self.scenario,
            s.seed,
            design_name(s.design),
            s.instances
        );
        Some(format!("{:016x}", fnv1a64(key.as_bytes())))
    }

    /// The metadata of a file; `shard` (`"K/N"`, `"all"` for summaries, `"instance K"` for a
    /// replayed instance) is written for studies only.
    pub fn metadata(&self, shard: &str) -> Vec<(String, String)> {
        let kv = |k: &str, v: String| (format!("drumdrive.{k}"), v);
        let c = &self.computed_by;
        let mut meta = vec![
            kv("scenario", self.scenario.clone()),
            kv("version", env!("CARGO_PKG_VERSION").to_string()),
            kv("git_commit", env!("DRUMDRIVE_GIT_COMMIT").to_string()),
            kv("backend", c.backend.clone()),
            kv("precision", c.precision.clone()),
            kv("compute_id", c.compute_id()),
            kv("dt_s", format!("{:e}", self.dt)),
        ];
        if let (Some(s), Some(id)) = (self.study, self.study_id()) {
            meta.extend([
                kv("seed", s.seed.to_string()),
                kv("design", design_name(s.design).to_string()),
                kv("instances", s.instances.to_string()),
                kv("rng", RNG.to_string()),
                kv("shard", shard.to_string()),
                kv("study_id", id),
            ]);
        }
        meta.extend(c.device.iter().cloned());
        meta
    }
}

fn design_name(design: SamplingDesign) -> &'static str {
    match design {
        SamplingDesign::Random => "random",
        SamplingDesign::Lhs => "lhs",
        SamplingDesign::Saltelli => "saltelli",
        SamplingDesign::Subset => "subset",
    }
}
