//! `drumdrive validate SCENARIO [--instances N] [--precision f32|f64] [--out FILE]`: study
//! instances 0…N−1 on the CPU reference and on the GPU, compared statistic by statistic.

use super::backend::{gpu_context, PrecisionArg};
use super::study::resolved_scenario;
use crate::backends::gpu::{GpuStudyRunner, Precision, Tuning};
use crate::output::parquet::write_table;
use crate::output::spectra_table::SpectraTotals;
use crate::study::compare::{compare, f32_checks, f64_checks, fatigue_lines, table, Line, Pair};
use crate::study::outcome::{instance_params, run_instance, InstanceResult};
use crate::study::plan::StudyPlan;
use rayon::prelude::*;
use std::path::Path;
use std::process::ExitCode;

/// Runs the comparison; exit 0 pass, 1 tolerance failure, 2 adapter or device error.
pub fn validate(
    scenario: &Path,
    instances: u64,
    precision: Option<PrecisionArg>,
    adapter: Option<&str>,
    out: Option<&Path>,
) -> ExitCode {
    let device = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let failure = |e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    };
    let precision = match precision {
        Some(PrecisionArg::F64) => Precision::F64,
        _ => Precision::F32,
    };
    let context = match gpu_context(adapter) {
        Ok(c) => c,
        Err(e) => return device(&e),
    };
    let runner = match GpuStudyRunner::new(&context, precision, Tuning::default()) {
        Ok(r) => r,
        Err(e) => return device(&e),
    };
    let scenario = match resolved_scenario(scenario, Some(instances)) {
        Ok(s) => s,
        Err(e) => return failure(&e),
    };
    let plan = match StudyPlan::new(&scenario) {
        Ok(p) => p,
        Err(e) => return failure(&e),
    };
    let how = plan.integration();
    let inputs = match (0..instances)
        .into_par_iter()
        .map(|i| plan.inputs(i))
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(i) => i,
        Err(e) => return failure(&e),
    };
    let cpu = match inputs
        .par_iter()
        .map(|x| run_instance::<f64>(x, &how))
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(c) => c,
        Err(e) => return failure(&e),
    };
    let mut gpu: Vec<InstanceResult> = Vec::with_capacity(inputs.len());
    let mut gpu_spectra = Vec::new();
    for chunk in inputs.chunks(runner.max_chunk().max(1)) {
        match runner.run_chunk(chunk, &how) {
            Ok(r) => {
                gpu.extend(r.results);
                gpu_spectra.extend(r.spectra);
            }
            Err(e) => return device(&e),
        }
    }
    let smooth = inputs
        .iter()
        .all(|i| i.records.all_zero() && i.design.load.a_pick == 0.0);
    let checks = match precision {
        Precision::F32 => f32_checks(),
        Precision::F64 => f64_checks(if smooth { 1e-9 } else { 1e-6 }),
    };
    let pairs: Vec<Pair> = inputs
        .iter()
        .zip(cpu.iter().zip(&gpu))
        .map(|(input, (c, g))| {
            let p = instance_params(input, &how);
            let omega_s = p.motor.circuit.omega_s;
            Pair {
                instance: input.instance,
                cpu: c,
                gpu: g,
                cpu_max_slip: c
                    .stats
                    .and_then(|s| s.min_motor_speed)
                    .map(|m| (omega_s - m.value) / omega_s),
                breakdown_slip: p.motor.sk,
            }
        })
        .collect();
    let mut lines = compare(&pairs, &checks);
    if let Some(config) = how.fatigue {
        let window_s = (how.window.n_to - how.window.n_from) as f64 * how.dt;
        let mut cpu_totals = SpectraTotals::new(config, window_s, false);
        cpu.iter()
            .filter_map(|r| r.fatigue.as_ref())
            .for_each(|f| cpu_totals.add(f));
        let mut gpu_totals = SpectraTotals::new(config, window_s, false);
        gpu_spectra
            .iter()
            .for_each(|p| gpu_totals.add_pooled(p.instances, &p.spectra));
        lines.extend(fatigue_lines(&pairs, &cpu_totals, &gpu_totals));
    }
    let info = context.adapter_info();
    println!(
        "validate: {instances} instances, {:?} shaders on {} ({} {})",
        precision, info.name, info.driver, info.driver_info
    );
    print_lines(&lines);
    if let Some(path) = out {
        if let Err(e) = write_table(path, table(&lines), &[], true) {
            return failure(&e);
        }
    }
    if lines.iter().all(|l| l.passed) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn print_lines(lines: &[Line]) {
    println!(
        "{:<32} {:>9} {:>9} {:>8} {:>12} {:>11} {:>9} {:>7} {:>6} result",
        "statistic", "tol_rel", "floor", "compared", "worst_abs", "worst_rel", "instance", "beyond", ">5x"
    );
    for l in lines {
        println!(
            "{:<32} {:>9.1e} {:>9.1e} {:>8} {:>12.4e} {:>11.3e} {:>9} {:>7} {:>6} {}",
            l.statistic,
            l.tol.rel,
            l.tol.floor,
            l.compared,
            l.worst_abs,
            l.worst_rel,
            l.worst_instance.map_or("-".to_string(), |i| i.to_string()),
            l.beyond,
            l.beyond_5x,
            if l.passed { "pass" } else { "FAIL" }
        );
    }
}
