//! Output: the time-series columns.

pub mod timeseries;
