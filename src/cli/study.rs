//! `drumdrive study SCENARIO --out DIR [--instances N | --design FILE] [--threads N] [--shard K/N]
//! [--force]`,
//! `drumdrive summarize DIR [--allow-mixed]` and `drumdrive compare DIR_A DIR_B`: the
//! library's [`crate::study::execute`], [`StudyDir::summarize_with`] and
//! [`crate::study::paired`], with a progress bar and what they wrote.

use super::progress::instances_bar;
use crate::backends::Backend;
use crate::output::parquet::write_table;
use crate::scenario::design_file::DesignTable;
use crate::study::directory::{StudyDir, Summaries};
use crate::study::execute::{run, study_scenario, StopReport, StudyOptions};
use crate::study::paired::compare_studies;
use crate::study::summary::summaries_report;
use std::path::Path;

/// `drumdrive study`.
pub fn study(
    scenario: &Path,
    out: &Path,
    instances: Option<u64>,
    design: Option<&Path>,
    opts: &StudyOptions,
    backend: &dyn Backend,
) -> anyhow::Result<()> {
    let mut scenario = study_scenario(scenario, instances)?;
    if let Some(file) = design {
        scenario = scenario.with_design_table(DesignTable::read(file, &scenario)?)?;
    }
    super::warn(&scenario);
    let mut bar = None;
    let report = run(&scenario, &StudyDir::new(out), opts, backend, &mut |p| {
        bar.get_or_insert_with(|| instances_bar(p.total, p.steps_per_instance))
            .set_position(p.done)
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    println!(
        "wrote {} ({} instances: {})",
        report.part.display(),
        report.instances,
        report.fates.text()
    );
    if let Some(w) = report.fates.invalid_warning() {
        eprintln!("warning: {w}");
    }
    if let Some(s) = &report.stop {
        println!("{}", stop_text(s));
    }
    match &report.summaries {
        Some(s) => print_summaries(s),
        None => Ok(()),
    }
}

/// `drumdrive summarize DIR [--allow-mixed]`.
pub fn summarize(out: &Path, allow_mixed: bool) -> anyhow::Result<()> {
    print_summaries(&StudyDir::new(out).summarize_with(allow_mixed)?)
}

/// `drumdrive compare DIR_A DIR_B [--out FILE]`.
pub fn compare(a: &Path, b: &Path, out: &Path) -> anyhow::Result<()> {
    let c = compare_studies(&StudyDir::new(a), &StudyDir::new(b))?;
    write_table(out, c.table(), &c.metadata(), true)?;
    println!("{}", c.report());
    println!("wrote {}", out.display());
    Ok(())
}

/// `stopped after round 3 at 3072 instances: every rule holds (rel_half_width 0.18, …)`, or
/// that `max_instances` was reached first, and where the rounds are.
fn stop_text(s: &StopReport) -> String {
    let r = &s.last;
    let values: Vec<String> = [
        ("rel_half_width", r.rel_half_width),
        ("abs_half_width", r.abs_half_width),
        ("cov", r.cov),
        ("mean_rel_half_width", r.mean_rel_half_width),
    ]
    .iter()
    .filter_map(|(name, v)| v.map(|v| format!("{name} {v:.4}")))
    .collect();
    let outcome = if r.met {
        format!("stopped after round {} at {} instances: every rule holds", r.round, r.n)
    } else {
        format!(
            "reached max_instances = {} after round {} before every rule held",
            s.max_instances, r.round
        )
    };
    format!("{outcome} ({}); rounds in {}", values.join(", "), s.path.display())
}

fn print_summaries(s: &Summaries) -> anyhow::Result<()> {
    println!("{}", summaries_report(&s.summary, &s.exceedance)?);
    println!("wrote {} and {}", s.summary.display(), s.exceedance.display());
    println!("wrote {}", s.categories.display());
    println!("wrote {}", s.sensitivity.display());
    Ok(())
}
