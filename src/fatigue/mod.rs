//! Fatigue of the drum drive: streaming rainflow counts of the mesh forces and shaft torques,
//! tooth load spectra from engagements, Miner damage and lives (issue: fatigue library).
//!
//! Everything here is pure and streaming: accumulators take one end-of-step state at a time,
//! hold fixed-size state (allocated once per instance, never grown per sample) and do no I/O.
//! The rainflow counter ([`rainflow`]) is the CPU twin of a WGSL counter and is specified
//! step by step so that both count the same cycles; [`record::InstanceFatigue`] wires all
//! accumulators of one instance behind one `record` call.
//!
//! Sources: ASTM E1049-85 (2017) §5.4.4 (rainflow counting); ISO 6336-2:2019, -3:2019 and
//! -5:2016 (tooth S–N curves for case-hardened steel, MQ); Goodman's mean-stress line.

pub mod engagement;
pub mod flanks;
pub mod histogram;
pub mod levels;
pub mod rainflow;
pub mod record;
pub mod sn;
pub mod spectra;
