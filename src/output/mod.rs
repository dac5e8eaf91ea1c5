//! What the engine writes to disk, kept apart from the physics.
//!
//! - [`files`]: temporary names unique to this process, registered for removal on a signal,
//!   and the commit that moves a set of complete files into place at once.
//! - [`parquet`]: named, typed columns written to Parquet files (snappy, key-value metadata in the
//!   footer) through a temporary file that is renamed into place only once complete, and read
//!   back for tests and summaries.
//! - [`signals`]: SIGINT/SIGTERM remove this process's temporary files; SIGXFSZ is ignored.
//! - [`text`]: the short tables `drumdrive run` prints.
//! - [`timeseries`]: the columns of `timeseries.parquet`.

pub mod files;
pub mod parquet;
pub mod signals;
pub mod spectra_table;
pub mod text;
pub mod timeseries;
