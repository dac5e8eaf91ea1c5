//! `drumdrive modes SCENARIO`.

use crate::model::modes::report;
use crate::output::text::modes_report;
use crate::scenario::Scenario;
use std::path::Path;

pub fn modes(path: &Path) -> anyhow::Result<()> {
    let scenario = Scenario::from_path(path)?;
    println!("{}", modes_report(&report(&scenario.params())?, scenario.run().dt));
    Ok(())
}
