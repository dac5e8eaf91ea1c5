//! `drumdrive study SCENARIO --out DIR [--instances N] [--threads N] [--shard K/N] [--force]`
//! and `drumdrive summarize DIR`.

use super::backend::Backend;
use crate::output::parquet::{column_names, read_column, read_table, write_table, TableWriter};
use crate::output::spectra_table::SpectraTotals;
use crate::scenario::study::{Threshold, ThresholdOp};
use crate::scenario::Scenario;
use crate::study::engine::{run_study, Execution, Shard, StudyBackend};
use crate::study::plan::StudyPlan;
use crate::study::provenance::Provenance;
use crate::study::provenance::DEVICE_KEYS;
use crate::study::summary::{exceedance_table, fatigue_statistics, summary_table, Rows};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `drumdrive study`.
pub struct StudyArgs<'a> {
    pub scenario: &'a Path,
    pub out: &'a Path,
    pub instances: Option<u64>,
    pub threads: Option<usize>,
    pub shard: Shard,
    /// Instances per chunk; default 256 on the CPU, the device's largest on the GPU.
    pub chunk: Option<usize>,
    pub force: bool,
    pub backend: &'a Backend,
}

/// The scenario with `--instances` applied.
pub fn resolved_scenario(path: &Path, instances: Option<u64>) -> anyhow::Result<Scenario> {
    let scenario = Scenario::from_path(path)?;
    if scenario.study().is_none() {
        bail!("scenario {} has no [study] section", path.display());
    }
    Ok(match instances {
        Some(n) => scenario.with_instances(n)?,
        None => scenario,
    })
}

/// The study's provenance on `backend`.
pub fn provenance(scenario: &Scenario, backend: &Backend) -> Provenance {
    let study = scenario.study().expect("checked by resolved_scenario");
    Provenance {
        scenario: scenario.resolved_text(),
        seed: study.seed,
        design: study.design,
        instances: study.instances,
        dt: scenario.run().dt,
        backend: backend.name().into(),
        precision: backend.precision().into(),
        device: backend.metadata(),
    }
}

pub fn study(args: &StudyArgs) -> anyhow::Result<()> {
    let scenario = resolved_scenario(args.scenario, args.instances)?;
    let plan = StudyPlan::new(&scenario)?;
    let how = plan.integration();
    let prov = provenance(&scenario, args.backend);
    let part = args.out.join("instances").join(args.shard.file_name());
    super::run::refuse_existing(&[&part], args.force)?;
    std::fs::create_dir_all(part.parent().expect("has a parent"))
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let exec = Execution {
        threads: args
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        chunk: args.chunk.unwrap_or(match args.backend {
            Backend::Cpu => 256,
            Backend::Gpu { runner, .. } => runner.max_chunk(),
        }),
        shard: args.shard,
    };
    let shard_text = format!("{}/{}", args.shard.k, args.shard.n);
    let mut writer = TableWriter::create(&part, &prov.metadata(&shard_text), args.force)?;
    let mine = args.shard.instances(plan.instances()).count() as u64;
    let bar = instances_bar(mine, how.window.n_to as u64);
    let backend = match args.backend {
        Backend::Cpu => StudyBackend::Cpu,
        Backend::Gpu { runner, .. } => StudyBackend::Gpu(runner),
    };
    let spectra = run_study(
        &plan,
        &how,
        &exec,
        &backend,
        &mut |t| Ok(writer.write(t)?),
        &mut |done| bar.set_position(done),
    )?;
    bar.finish_and_clear();
    writer.finish()?;
    println!("wrote {} ({mine} instances)", part.display());
    if let Some(totals) = &spectra {
        let path = args.out.join("spectra").join(args.shard.file_name());
        std::fs::create_dir_all(path.parent().expect("has a parent"))?;
        write_table(
            &path,
            totals.table(),
            &spectra_metadata(&prov, &shard_text, totals),
            true,
        )?;
    }
    if args.shard == Shard::ALL {
        write_summaries(args.out, &[part], &scenario, &prov)?;
        if let Some(totals) = &spectra {
            write_table(
                &args.out.join("spectra.parquet"),
                totals.table(),
                &spectra_metadata(&prov, "all", totals),
                true,
            )?;
        }
    }
    Ok(())
}

/// Provenance plus the spectra's own keys.
fn spectra_metadata(prov: &Provenance, shard: &str, totals: &SpectraTotals) -> Vec<(String, String)> {
    let mut meta = prov.metadata(shard);
    meta.extend(totals.metadata());
    meta
}

/// Sums the shards' spectra parts into `DIR/spectra.parquet` (when the study has fatigue).
fn merge_spectra(out: &Path, n: u64, scenario: &Scenario, prov: &Provenance) -> anyhow::Result<()> {
    let Some(config) = scenario.fatigue().map(|f| f.config().expect("validated")) else {
        return Ok(());
    };
    let study = scenario.study().expect("study scenario");
    let dt = scenario.run().dt;
    let window_s = ((study.t_to / dt).round() - (study.t_from / dt).round()) * dt;
    let mut totals = SpectraTotals::new(config, window_s, false);
    for k in 0..n {
        let path = out.join("spectra").join(Shard { k, n }.file_name());
        let t = read_table(&path).with_context(|| format!("spectra part {k} of {n}"))?;
        let count = t
            .metadata()
            .get("drumdrive.fatigue.instances")
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        totals.add_table(&t, count)?;
    }
    write_table(
        &out.join("spectra.parquet"),
        totals.table(),
        &spectra_metadata(prov, "all", &totals),
        true,
    )?;
    Ok(())
}

/// A bar over instances that also shows instance-steps per second.
fn instances_bar(total: u64, steps_per_instance: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let start = Instant::now();
    bar.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:40} {pos}/{len} instances, {msg}, eta {eta}")
            .expect("valid template"),
    );
    let rate_bar = bar.clone();
    bar.set_message("starting");
    std::thread::spawn(move || {
        while !rate_bar.is_finished() {
            let rate = rate_bar.position() as f64 * steps_per_instance as f64 / start.elapsed().as_secs_f64();
            rate_bar.set_message(format!("{:.3e} instance-steps/s", rate));
            std::thread::sleep(std::time::Duration::from_millis(500));
        }
    });
    bar
}

/// Writes `DIR/summary.parquet` and `DIR/exceedance.parquet` from `parts`. With fatigue, the
/// damages and lives join the summary, and `target_life_h` adds `life < target` thresholds.
fn write_summaries(out: &Path, parts: &[PathBuf], scenario: &Scenario, prov: &Provenance) -> anyhow::Result<()> {
    let rows = Rows::open(parts)?;
    let meta = prov.metadata("all");
    let columns = column_names(&parts[0])?;
    let extra = fatigue_statistics(&columns.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    let mut thresholds = scenario.study().expect("study scenario").threshold.clone();
    if let Some(target) = scenario.fatigue().and_then(|f| f.target_life_h) {
        let lives = extra.iter().filter(|c| c.starts_with("life_h_"));
        thresholds.extend(lives.map(|c| Threshold {
            statistic: c.clone(),
            op: ThresholdOp::Less,
            value: target,
        }));
    }
    let thresholds = &thresholds;
    write_table(&out.join("summary.parquet"), summary_table(&rows, &extra)?, &meta, true)?;
    write_table(
        &out.join("exceedance.parquet"),
        exceedance_table(&rows, thresholds)?,
        &meta,
        true,
    )?;
    println!(
        "wrote {} and {}",
        out.join("summary.parquet").display(),
        out.join("exceedance.parquet").display()
    );
    Ok(())
}

/// `drumdrive summarize DIR`: checks that parts 0…N−1 are all present with one study id and
/// writes the summaries, bit-equal to an unsharded run's.
pub fn summarize(out: &Path) -> anyhow::Result<()> {
    let dir = out.join("instances");
    let mut found: Vec<(u64, u64, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(&dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        if let Some((k, n)) = parse_part_name(&name) {
            found.push((k, n, path));
        }
    }
    found.sort();
    let Some(&(_, n, _)) = found.first() else {
        bail!("no part-K-of-N.parquet files in {}", dir.display())
    };
    if let Some((_, other, p)) = found.iter().find(|(_, m, _)| *m != n) {
        bail!(
            "{} belongs to a split into {other} shards, the others to {n}",
            p.display()
        );
    }
    let present: Vec<u64> = found.iter().map(|(k, _, _)| *k).collect();
    let missing: Vec<u64> = (0..n).filter(|k| !present.contains(k)).collect();
    if !missing.is_empty() {
        bail!("parts {missing:?} of {n} are missing in {}", dir.display());
    }
    let parts: Vec<PathBuf> = found.into_iter().map(|(_, _, p)| p).collect();
    let metas: Vec<_> = parts
        .iter()
        .map(|p| read_column(p, "instance").map(|t| t.metadata().clone()))
        .collect::<Result<_, _>>()?;
    let id = |m: &std::collections::BTreeMap<String, String>| m.get("drumdrive.study_id").cloned().unwrap_or_default();
    if let Some((p, m)) = parts.iter().zip(&metas).find(|(_, m)| id(m) != id(&metas[0])) {
        bail!(
            "{} has study id {} but part 0 has {}: the parts are not one study",
            p.display(),
            id(m),
            id(&metas[0])
        );
    }
    let text = metas[0]
        .get("drumdrive.scenario")
        .context("part 0 has no drumdrive.scenario metadata")?;
    let scenario = Scenario::from_toml_str(text, "drumdrive.scenario of part 0")?;
    let mut prov = provenance(&scenario, &Backend::Cpu);
    prov.backend = metas[0].get("drumdrive.backend").cloned().unwrap_or(prov.backend);
    prov.precision = metas[0].get("drumdrive.precision").cloned().unwrap_or(prov.precision);
    prov.device = DEVICE_KEYS
        .iter()
        .filter_map(|k| metas[0].get(*k).map(|v| (k.to_string(), v.clone())))
        .collect();
    write_summaries(out, &parts, &scenario, &prov)?;
    merge_spectra(out, n, &scenario, &prov)
}

/// `(K, N)` of `part-K-of-N.parquet`.
fn parse_part_name(name: &str) -> Option<(u64, u64)> {
    let rest = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
    let (k, n) = rest.split_once("-of-")?;
    Some((k.parse().ok()?, n.parse().ok()?))
}
