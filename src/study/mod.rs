//! Monte Carlo studies: per-instance inputs, integration, rows, summaries.

pub mod compare;
pub mod directory;
pub mod engine;
pub mod execute;
pub mod fates;
pub mod paired;
pub mod parts;
pub mod plan;
pub mod resume;
pub mod rows;
pub mod sensitivity;
pub mod shard;
pub mod stop;
pub mod subset;
pub mod summary;
