//! Monte Carlo studies: per-instance inputs, integration, rows, summaries.

pub mod compare;
pub mod engine;
pub mod inputs;
pub mod outcome;
pub mod plan;
pub mod provenance;
pub mod rows;
pub mod summary;
