//! drumdrive: reliability studies of the drum drive of a long-wall coal shearer.
//!
//! The physics is specified in `MODEL.md` (shared with the project); [`model`] implements it,
//! [`backends`] integrate it.

pub mod backends;
pub mod cli;
pub mod model;
pub mod output;
pub mod run;
pub mod scenario;
pub mod stats;
pub mod study;
