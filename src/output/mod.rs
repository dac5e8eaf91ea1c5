//! What the engine writes to disk, kept apart from the physics.
//!
//! - [`parquet`]: named, typed columns written to Parquet files (snappy, key-value metadata in the
//!   footer) through a temporary file that is renamed into place only once complete, and read
//!   back for tests and summaries.
//! - [`timeseries`]: the columns of `timeseries.parquet`.

pub mod parquet;
pub mod spectra_table;
pub mod timeseries;
