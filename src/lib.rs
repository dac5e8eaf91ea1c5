//! drumdrive: reliability studies of the drum drive of a long-wall coal shearer.
//!
//! The physics is specified in `MODEL.md` (shared with the project); [`model`] implements it,
//! [`backends`] integrate it. [`sampling`] draws the uncertain parameters and event counts,
//! [`stats`] summarises the results.

pub mod backends;
pub mod cli;
pub mod fatigue;
pub mod model;
pub mod output;
pub mod sampling;
pub mod scenario;
pub mod stats;
pub mod study;
