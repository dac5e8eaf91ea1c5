//! Monte Carlo studies: per-instance inputs, integration, rows, summaries.

pub mod inputs;
pub mod outcome;
pub mod rows;
