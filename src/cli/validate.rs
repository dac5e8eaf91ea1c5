//! `drumdrive validate SCENARIO [--instances N] [--precision f32|f64] [--out FILE]`: the
//! library's [`crate::study::compare::compare_backends`] of the GPU against the CPU reference,
//! printed; exit 0 pass, 1 tolerance failure, 2 adapter or device error.

use super::progress::{Progress, Work};
use crate::backends::cpu::CpuBackend;
use crate::backends::{select, Backend, BackendChoice, BackendKind};
use crate::integration::Precision;
use crate::output::parquet::write_table;
use crate::study::compare::{compare_backends, limited_report, report, table, ValidateError, Validation};
use crate::study::execute::study_scenario;
use crate::study::plan::StudyPlan;
use std::path::Path;
use std::process::ExitCode;

/// Runs the comparison on the GPU the options name.
pub fn validate(
    scenario: &Path,
    instances: u64,
    precision: Option<Precision>,
    adapter: Option<&str>,
    out: Option<&Path>,
    quiet: bool,
) -> ExitCode {
    let choice = BackendChoice {
        kind: BackendKind::Gpu,
        adapter: adapter.map(str::to_string),
        precision: Some(precision.unwrap_or(Precision::F32)),
    };
    let candidate = match select(&choice) {
        Ok(b) => b,
        Err(e) => return fail(&e, 2),
    };
    validate_on(scenario, instances, candidate.as_ref(), out, quiet)
}

/// Compares `candidate` with the CPU reference on the scenario's study instances.
pub fn validate_on(
    scenario: &Path,
    instances: u64,
    candidate: &dyn Backend,
    out: Option<&Path>,
    quiet: bool,
) -> ExitCode {
    let plan = match study_scenario(scenario, Some(instances)).map_err(anyhow::Error::from) {
        Ok(s) => {
            super::warn(&s);
            StudyPlan::new(&s).map_err(anyhow::Error::from)
        }
        Err(e) => Err(e),
    };
    let plan = match plan {
        Ok(p) => p,
        Err(e) => return fail(&e, 1),
    };
    if let Err(message) = crate::backends::cpu::lanes::width_from_env() {
        return fail(&message, 2);
    }
    let work = Work {
        label: "validate (the CPU, then the GPU)",
        unit: "instances",
        total: 2 * instances,
        steps_per_unit: plan.integration().window.n_to as u64,
    };
    let progress = Progress::new(work, None, quiet, std::time::Instant::now());
    let compared = compare_backends(&plan, instances, &CpuBackend, candidate, &mut |done| progress.set(done));
    progress.finish();
    let v = match compared {
        Ok(v) => v,
        Err(ValidateError::Candidate(b)) => return fail(&b, 2),
        Err(e) => return fail(&e, 1),
    };
    let device: Vec<String> = candidate.provenance().into_iter().map(|(_, v)| v).collect();
    if quiet {
        return exit_code(&v, out);
    }
    println!(
        "validate: {instances} instances, {:?} {} backend ({})",
        candidate.precision(),
        candidate.name(),
        device.join(", ")
    );
    println!("{}", report(&v.lines));
    println!("{}", limited_report(&v));
    exit_code(&v, out)
}

/// Writes the table to `out` when asked; 0 when `v` passed, 1 when it did not or the table
/// cannot be written.
fn exit_code(v: &Validation, out: Option<&Path>) -> ExitCode {
    if let Some(path) = out {
        if let Err(e) = write_table(path, table(&v.lines), &[], true) {
            return fail(&e, 1);
        }
    }
    if v.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn fail(e: &dyn std::fmt::Display, code: u8) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(code)
}
