//! Statistics: per-instance accumulators over a window.

pub mod instance;
