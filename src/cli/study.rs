//! `drumdrive study SCENARIO --out DIR [--instances N | --design FILE] [--threads N] [--shard K/N]
//! [--force | --resume | --dry-run] [--quiet]`,
//! `drumdrive summarize DIR [--allow-mixed]` and `drumdrive compare DIR_A DIR_B`: the
//! library's [`crate::study::execute`], [`StudyDir::summarize_with`] and
//! [`crate::study::paired`], with a progress bar and what they wrote.

use super::progress::{Progress, Work};
use crate::backends::Backend;
use crate::output::parquet::write_table;
use crate::scenario::design_file::DesignTable;
use crate::scenario::study::{SamplingDesign, ThresholdOp};
use crate::scenario::Scenario;
use crate::study::directory::{StudyDir, Summaries};
use crate::study::execute::{dry_run as probe, run, study_scenario, StopReport, StudyOptions, StudyReport};
use crate::study::paired::compare_studies;
use crate::study::resume::ShardState;
use crate::study::shard::Shard;
use crate::study::subset::SubsetReport;
use crate::study::summary::summaries_report;
use std::path::Path;
use std::time::Instant;

/// The study a command names: the scenario file, `--instances`, `--design`.
pub struct StudyInput<'a> {
    pub scenario: &'a Path,
    pub instances: Option<u64>,
    pub design: Option<&'a Path>,
}

impl StudyInput<'_> {
    /// The study scenario, with `--instances` or `--design` applied, its warnings printed.
    fn scenario(&self) -> anyhow::Result<Scenario> {
        let mut scenario = study_scenario(self.scenario, self.instances)?;
        if let Some(file) = self.design {
            scenario = scenario.with_design_table(DesignTable::read(file, &scenario)?)?;
        }
        super::warn(&scenario);
        Ok(scenario)
    }
}

/// `drumdrive study`.
pub fn study(
    input: &StudyInput,
    out: &Path,
    opts: &StudyOptions,
    quiet: bool,
    backend: &dyn Backend,
) -> anyhow::Result<()> {
    let scenario = input.scenario()?;
    let shard = (opts.shard != Shard::ALL).then(|| opts.shard.text());
    // The size of the work is known once the study has begun (a subset study's, only
    // roughly): the lines start now, saying `?` until then.
    let work = Work {
        label: "study",
        unit: "instances",
        total: 0,
        steps_per_unit: 0,
    };
    let progress = Progress::new(work, shard, quiet, Instant::now());
    let report = run(&scenario, &StudyDir::new(out), opts, backend, &mut |p| {
        progress.set_work(p.total, p.steps_per_instance);
        progress.set(p.done)
    });
    progress.finish();
    let report = report?;
    if let Some(w) = report.fates.invalid_warning() {
        eprintln!("warning: {w}");
    }
    if let Some(found) = &report.resume {
        found
            .removed
            .iter()
            .for_each(|p| eprintln!("resume: removed {}, left by a task that died", p.display()));
        if let ShardState::Incomplete { why } = &found.state {
            eprintln!(
                "resume: shard {} was incomplete ({why}); integrated it again",
                opts.shard.text()
            );
        }
    }
    if quiet {
        return Ok(());
    }
    if report.resume.is_some() {
        if let Some(text) = resumed_text(&report, opts.shard) {
            println!("{text}");
            return match &report.summaries {
                Some(s) => print_summaries(s),
                None => Ok(()),
            };
        }
    }
    if let Some(sub) = &report.subset {
        println!("{}", subset_text(sub));
        println!(
            "wrote {} ({} evaluations: {}), {} and {}",
            report.part.display(),
            report.instances,
            report.fates.text(),
            sub.path.display(),
            sub.exceedance.display()
        );
        return Ok(());
    }
    println!(
        "wrote {} ({} instances: {})",
        report.part.display(),
        report.instances,
        report.fates.text()
    );
    if let Some(s) = &report.stop {
        println!("{}", stop_text(s));
    }
    match &report.summaries {
        Some(s) => print_summaries(s),
        None => Ok(()),
    }
}

/// `shard 3/8 is complete in DIR/instances/part-3-of-8.parquet (3/8 cpu f64 (…)): nothing
/// to do`, when `--resume` integrated nothing.
fn resumed_text(report: &StudyReport, shard: Shard) -> Option<String> {
    let state = &report.resume.as_ref()?.state;
    let text = match state {
        ShardState::Complete { computed_by } => format!(
            "shard {} is complete in {} ({} instances, {computed_by}): nothing to do",
            shard.text(),
            report.part.display(),
            report.instances
        ),
        ShardState::SummariesMissing => format!(
            "shard {} is complete in {} ({} instances); wrote its missing summaries",
            shard.text(),
            report.part.display(),
            report.instances
        ),
        ShardState::Absent | ShardState::Incomplete { .. } => return None,
    };
    Some(text)
}

/// The estimate of a subset study and its cost against plain Monte Carlo's for the same CoV.
fn subset_text(s: &SubsetReport) -> String {
    let e = &s.estimate;
    let op = match s.event.op {
        ThresholdOp::Greater => ">",
        ThresholdOp::Less => "<",
    };
    let levels = e.runs.iter().map(|r| r.levels.len()).max().unwrap_or(0);
    if e.p == 0.0 {
        return format!(
            "subset simulation: no evaluation reached {} {op} {} after {levels} levels ({} \
             evaluations, {:.3e} instance-steps): p̂ = 0; the event may lie beyond what the inputs \
             can reach, or study.subset.max_levels is too few",
            s.event.statistic,
            s.event.value,
            e.evaluations,
            s.instance_steps()
        );
    }
    let plain = s.plain_instances();
    let plain_steps = plain * s.steps_per_instance as f64;
    let spread = match e.runs_cov {
        Some(c) if c > e.cov => format!(
            "\nwarning: the runs' own spread gives CoV {c:.3}, above the {:.3} from the chains: \
             the chains may not mix between the event's regions; trust the larger, or add runs",
            e.cov
        ),
        Some(c) => format!("\nthe runs' own spread gives CoV {c:.3}"),
        None => String::new(),
    };
    format!(
        "subset simulation: P({} {op} {}) = {:.3e}, CoV {:.3}, 95 % [{:.3e}, {:.3e}] (lognormal), \
         {levels} levels, {} run{}\n\
         cost: {} evaluations × {} steps = {:.3e} instance-steps ({} did not complete: counted as \
         events); plain Monte Carlo needs (1 − p)/(p·CoV²) = {:.3e} instances = {:.3e} \
         instance-steps for the same CoV ({:.1}× as many)",
        s.event.statistic,
        s.event.value,
        e.p,
        e.cov,
        s.interval.0,
        s.interval.1,
        e.runs.len(),
        if e.runs.len() == 1 { "" } else { "s" },
        e.evaluations,
        s.steps_per_instance,
        s.instance_steps(),
        s.failed,
        plain,
        plain_steps,
        plain_steps / s.instance_steps()
    ) + &spread
}

/// `drumdrive study --dry-run`: the work and the estimated time, nothing written.
pub fn dry_run(input: &StudyInput, out: &Path, opts: &StudyOptions, backend: &dyn Backend) -> anyhow::Result<()> {
    let scenario = input.scenario()?;
    let d = probe(&scenario, &StudyDir::new(out), opts, backend)?;
    // A stopped study and a subset study decide their counts as they run: d gives the most.
    let stopped = scenario
        .study()
        .is_some_and(|s| s.stop.is_some() || s.design == SamplingDesign::Subset);
    println!(
        "dry run of study {}, shard {}: {}{} instances × {} steps = {:.4e} instance-steps",
        d.study_id,
        opts.shard.text(),
        if stopped { "at most " } else { "" },
        d.instances,
        d.steps_per_instance,
        d.instance_steps() as f64
    );
    println!(
        "probe: {} instances × {} steps on {} {}: {:.3e} instance-steps/s",
        d.probe_instances,
        d.probe_steps,
        backend.name(),
        backend.precision().name(),
        d.rate
    );
    println!(
        "estimated time: {} at that rate; nothing written",
        clock(d.estimate_s())
    );
    Ok(())
}

/// `2 h 05 min 10 s`, `3 min 20 s`, `12 s`.
fn clock(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, sec) => format!("{sec} s"),
        (0, min, sec) => format!("{min} min {sec:02} s"),
        (h, min, sec) => format!("{h} h {min:02} min {sec:02} s"),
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
