//! `drumdrive modes SCENARIO [--campbell FILE]`.

use crate::model::modes::{report, ModeReport};
use crate::model::params::Params;
use crate::output::text::modes_report;
use crate::report::campbell::{self, Campbell};
use crate::report::Format;
use crate::scenario::Scenario;
use std::path::Path;

/// Prints the modes report of the scenario at `path`; with `campbell` also draws the
/// Campbell diagram there (its format checked before anything else) and lists the crossings.
pub fn modes(path: &Path, campbell: Option<&Path>) -> anyhow::Result<()> {
    let diagram = campbell
        .map(|file| campbell::format_of(file).map(|f| (file, f)))
        .transpose()?;
    let scenario = Scenario::from_path(path)?;
    let params = scenario.params();
    let modes = report(&params)?;
    println!("{}", modes_report(&modes, scenario.run().dt));
    if let Some((file, format)) = diagram {
        draw_campbell(&params, &modes, file, format)?;
    }
    Ok(())
}

/// Writes the Campbell diagram of `params` to `file` and prints what it shows: the speed
/// range, the modes left out, then one line per crossing by speed, or `no crossings`.
fn draw_campbell(params: &Params<f64>, modes: &ModeReport, file: &Path, format: Format) -> anyhow::Result<()> {
    let diagram = Campbell::new(params, &modes.mean_hz);
    campbell::write(&diagram, file, format)?;
    let left_out: String = diagram
        .rigid
        .iter()
        .map(|m| format!("; rigid-body mode {} left out", m.number))
        .collect();
    println!(
        "campbell diagram: {} (motor speed 0 to synchronous {:.1} rad/s, mean mesh stiffness{left_out})",
        file.display(),
        diagram.synchronous_rad_s,
    );
    let crossings = diagram.crossings();
    if crossings.is_empty() {
        println!("no crossings");
    }
    crossings.iter().for_each(|c| println!("{c}"));
    Ok(())
}
