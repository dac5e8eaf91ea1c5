//! What a backend is asked and what it answers: the types below every backend and above the
//! model. A batch is a slice of [`InstanceInputs`] integrated as an [`Integration`] says, to
//! one [`InstanceResult`] each ([`Batch`]); a single case ([`SeriesCase`]) is integrated to a
//! time series ([`SeriesOutput`]). Both end in one [`Fate`].
//!
//! Nothing here integrates: [`crate::backends`] do, behind the
//! [`Backend`](crate::backends::Backend) interface.

pub mod inputs;
pub mod outcome;
pub mod request;

pub use inputs::InstanceInputs;
pub use outcome::{diverges, Batch, Fate, InstanceResult, PooledSpectra, SeriesOutput};
pub use request::{default_max_compression, Integration, Precision, SeriesCase, COMPRESSION_BOUND_FACTOR};
