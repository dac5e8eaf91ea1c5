//! `drumdrive modes SCENARIO`.

use crate::model::modes::report;
use crate::scenario::Scenario;
use std::path::Path;

pub fn modes(path: &Path) -> anyhow::Result<()> {
    let scenario = Scenario::from_path(path)?;
    let r = report(&scenario.params())?;
    println!("Natural frequencies of the linearised mechanics (MODEL.md §9), Hz");
    println!("{:>4} {:>14} {:>18}", "mode", "mean stiffness", "stiffest instant");
    for (i, (m, s)) in r.mean_hz.iter().zip(&r.stiffest_hz).enumerate() {
        println!("{:>4} {:>14.2} {:>18.2}", i + 1, m, s);
    }
    match r.mesh_frequency_hz {
        Some(f) => println!("mesh frequency at the loaded steady speed: {f:.3} Hz"),
        None => println!("mesh frequency: no loaded steady state (base load above breakdown)"),
    }
    println!(
        "largest stable RK4 step: {:.3} µs (2√2/ωmax at the stiffest instant)",
        r.dt.max_stable_s * 1e6
    );
    println!(
        "recommended step: {:.3} µs (1/40 of the shortest period at mean stiffness)",
        r.dt.recommended_s * 1e6
    );
    println!("scenario step: {:.3} µs", scenario.run().dt * 1e6);
    Ok(())
}
