//! drumdrive: reliability studies of the drum drive of a long-wall coal shearer.
//!
//! The physics is specified in `MODEL.md` (shared with the project); [`model`] implements it,
//! pure (no I/O, no GPU). [`backends`] integrate it behind one interface,
//! [`backends::Backend`]: the f64 CPU reference and, with the default feature `gpu`, WGSL
//! compute shaders through wgpu. The types a backend takes and gives live below both in
//! [`integration`]. [`scenario`] reads TOML scenarios, [`sampling`] draws the uncertain
//! parameters and event counts, [`study`] plans, runs and summarises Monte Carlo studies,
//! [`stats`] and [`fatigue`] reduce results, [`output`] writes Parquet with the
//! [`provenance`] that reproduces any row, [`run`] is a single run into a directory, and
//! [`cli`] is the command line over all of it.
//!
//! # Determinism contract
//!
//! An instance's inputs depend on (seed, instance index) alone under the `random` design (and
//! also on the instance count under `lhs`): every draw comes from a Philox stream keyed by
//! the seed and the parameter's path. Each instance is integrated alone, in a fixed order of
//! operations, so on a given backend a study's rows are bitwise identical for any thread
//! count, chunk size and shard split, and the summaries of a sharded study are bit-equal to
//! the unsharded one's (`tests/study_determinism.rs`). `run --study-instance K` replays row
//! K bit for bit on the CPU reference. The GPU backend is bitwise reproducible on one adapter
//! and driver for any chunking; against the CPU it agrees within the explicit tolerances of
//! [`study::compare`].
//!
//! # Example: one instance on the CPU reference
//!
//! ```
//! use drumdrive::backends::{cpu::CpuBackend, Backend};
//! use drumdrive::integration::{Fate, SeriesCase};
//! use drumdrive::model::initial::{initial_state, Start};
//! use drumdrive::scenario::Scenario;
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper-dynamic-loaded.toml");
//! let scenario = Scenario::from_path(path.as_ref()).unwrap();
//! let params = scenario.params();
//! let steps = 2_000; // 10 ms at dt = 5 µs
//! let case = SeriesCase {
//!     initial: initial_state(&params, Start::Loaded).unwrap(),
//!     window: SeriesCase::default_window(&params, steps),
//!     steps,
//!     record_every: Some(100),
//!     max_compression: 1e-3,
//!     fatigue: None,
//!     params,
//! };
//! let out = CpuBackend.integrate_series(&case, &mut |_| {}).unwrap();
//! assert_eq!(out.fate, Fate::Completed);
//! assert_eq!(out.series.len(), 21); // rows 0, 100, …, 2000
//! let peak = out.stats.peak_sp.unwrap().value;
//! assert!(peak > 4.0e4 && peak < 8.0e4, "peak sun–planet force {peak} N");
//! ```

pub mod backends;
pub mod cli;
pub mod fatigue;
pub mod integration;
pub mod model;
pub mod output;
pub mod provenance;
pub mod report;
pub mod run;
pub mod sampling;
pub mod scenario;
pub mod stats;
pub mod study;
