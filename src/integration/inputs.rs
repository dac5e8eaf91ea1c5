//! One instance's inputs, as a study plan draws them (`study::plan::StudyPlan`): everything
//! needed to reproduce its row. Backends take any such inputs, not a range of indices, so
//! outside designs and sampler chains can submit their own.

use crate::model::design::{Design, PulseDesign};
use crate::model::teeth::ToothRecords;

/// The inputs of instance `instance`.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceInputs {
    /// Instance index in the study, 0-based.
    pub instance: u64,
    /// The design with the toleranced parameters drawn and the inclusions appended to
    /// `load.pulse` after the scenario's own pulses.
    pub design: Design,
    /// Every tooth's error record.
    pub records: ToothRecords,
    /// The drawn values of the toleranced scalar parameters, in the order of
    /// the study plan's `scalar_columns`.
    pub scalars: Vec<f64>,
    /// The inclusions drawn for this instance (also in `design.load.pulse`), in arrival order;
    /// `tau` in seconds.
    pub inclusions: Vec<PulseDesign>,
}
