//! The files of studies and runs (issue 10, items 7 and 10), each test named after the bug it
//! guards against: `summarize` proves that the parts form one complete study (canonical
//! names, each part exactly its shard's instances, every page decodes, one study id, one
//! compute id unless `--allow-mixed`); temporary names are unique per process and removed on
//! SIGINT/SIGTERM; the summary set is written all-or-nothing and removed when a shard makes it
//! stale; `run` proves its output writable before integrating; a file-size limit is an error;
//! an empty shard and a missing adapter get clear messages; errors name the path that failed.

mod common;

use arrow::record_batch::RecordBatch;
use common::{drumdrive, drumdrive_ok};
use drumdrive::output::parquet::read_table;
use drumdrive::provenance::ComputedBy;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The shipped CI study (tolerances, a pulse, fatigue) with `instances` instances over
/// 0.1–`t_to` s and seed `seed`, written to `dir/NAME.toml`.
fn scenario(dir: &Path, name: &str, instances: u64, t_to: f64, seed: u64) -> PathBuf {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/gpu-validate.toml")).unwrap();
    let text = text
        .replace("instances = 256", &format!("instances = {instances}"))
        .replace("t_to = 0.16", &format!("t_to = {t_to}"))
        .replace("seed = 20261213", &format!("seed = {seed}"));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// A path as an argument.
fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `study SCENARIO --out OUT` with `extra` arguments, which must succeed.
fn study(scenario: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["study", arg(scenario), "--out", arg(out)];
    args.extend(extra);
    drumdrive_ok(&args);
}

/// A study of 12 instances split into `n` shards in `dir/out`, with its scenario.
fn sharded(dir: &Path, n: u64) -> (PathBuf, PathBuf) {
    let s = scenario(dir, "s", 12, 0.11, 7);
    let out = dir.join("out");
    for k in 0..n {
        study(&s, &out, &["--shard", &format!("{k}/{n}")]);
    }
    (s, out)
}

/// Stderr, lossily.
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts that `o` failed with exit code 1 and that its stderr holds every one of `parts`.
fn assert_fails_saying(o: &Output, parts: &[&str]) {
    let text = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    for p in parts {
        assert!(text.contains(p), "stderr lacks {p:?}:\n{text}");
    }
}

/// The files below `dir` (not directories), as paths relative to it; `dot` selects the
/// dot-files (temporaries) or the visible ones.
fn files(dir: &Path, dot: bool) -> Vec<String> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for e in entries {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        if e.file_type().unwrap().is_dir() {
            found.extend(files(&e.path(), dot).into_iter().map(|f| format!("{name}/{f}")));
        } else if name.starts_with('.') == dot {
            found.push(name);
        }
    }
    found.sort();
    found
}

/// A file's key-value metadata.
fn meta(path: &Path) -> BTreeMap<String, String> {
    read_table(path).unwrap().metadata().clone()
}

/// Rewrites the Parquet file `src` as `dst` (which may be `src`) with `edit` applied to its
/// key-value metadata and `rows` to its record batches.
fn rewrite(
    src: &Path,
    dst: &Path,
    edit: impl Fn(&mut BTreeMap<String, String>),
    rows: impl Fn(Vec<RecordBatch>) -> Vec<RecordBatch>,
) {
    let builder = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(src).unwrap()).unwrap();
    let mut kv: BTreeMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .filter(|kv| kv.key != "ARROW:schema")
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect();
    edit(&mut kv);
    let schema = builder.schema().clone();
    let batches = rows(builder.build().unwrap().map(|b| b.unwrap()).collect());
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(kv.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect()))
        .build();
    let bytes = {
        let mut buf = Vec::new();
        let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props)).unwrap();
        for b in &batches {
            w.write(b).unwrap();
        }
        w.close().unwrap();
        buf
    };
    std::fs::write(dst, bytes).unwrap();
}

/// Keeps the metadata as it is.
fn same_meta(_: &mut BTreeMap<String, String>) {}

/// Keeps the rows as they are.
fn same_rows(b: Vec<RecordBatch>) -> Vec<RecordBatch> {
    b
}

/// Sets `drumdrive.shard` to `shard`.
fn shard_key(shard: &'static str) -> impl Fn(&mut BTreeMap<String, String>) {
    move |m| {
        m.insert("drumdrive.shard".into(), shard.into());
    }
}

/// `summarize OUT` with `extra` arguments.
fn summarize(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["summarize", arg(out)];
    args.extend(extra);
    drumdrive(&args)
}

// ---- item 7: summarize proves the parts form one complete study ----

#[test]
fn summarize_refuses_a_part_holding_another_shards_instances() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let parts = out.join("instances");
    // Shard 0's rows under shard 1's name and key: study id and shard key agree, the rows do not.
    rewrite(
        &parts.join("part-0-of-2.parquet"),
        &parts.join("part-1-of-2.parquet"),
        shard_key("1/2"),
        same_rows,
    );
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &[
            "part-1-of-2.parquet",
            "does not hold the instances of its shard",
            "row 0 holds instance 0",
        ],
    );
    assert!(!out.join("summary.parquet").exists());
}

#[test]
fn summarize_refuses_a_part_named_for_another_shard() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let parts = out.join("instances");
    std::fs::copy(parts.join("part-0-of-2.parquet"), parts.join("part-1-of-2.parquet")).unwrap();
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["part-1-of-2.parquet", "says it holds shard 0/2"]);
}

#[test]
fn summarize_refuses_a_part_with_a_duplicated_instance() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let part = out.join("instances").join("part-1-of-2.parquet");
    rewrite(&part, &part, same_meta, |b| {
        let first = b[0].slice(0, 1);
        let mut all = vec![first];
        all.extend(b);
        all
    });
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["part-1-of-2.parquet", "row 1 holds instance 1", "has 3"]);
}

#[test]
fn summarize_refuses_parts_whose_instance_total_is_not_the_studys() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let part = out.join("instances").join("part-1-of-2.parquet");
    rewrite(&part, &part, same_meta, |b| {
        let rows = b[0].num_rows();
        vec![b[0].slice(0, rows - 1)]
    });
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &[
            "part-1-of-2.parquet",
            "it holds 5 rows",
            "a study of 12 instances has 6",
        ],
    );
}

#[test]
fn summarize_refuses_an_alias_part_name() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 3);
    let parts = out.join("instances");
    std::fs::copy(parts.join("part-1-of-3.parquet"), parts.join("part-01-of-3.parquet")).unwrap();
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["part-01-of-3.parquet", "is an alias of `part-1-of-3.parquet`"]);
    assert!(!out.join("summary.parquet").exists());
}

#[test]
fn summarize_refuses_a_part_whose_k_is_not_below_n() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 3);
    let parts = out.join("instances");
    std::fs::copy(parts.join("part-0-of-3.parquet"), parts.join("part-3-of-3.parquet")).unwrap();
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["part-3-of-3.parquet", "0 ≤ K < N"]);
}

#[test]
fn summarize_names_a_few_missing_parts_of_a_huge_split_without_listing_all() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 1);
    let parts = out.join("instances");
    std::fs::rename(parts.join("part-0-of-1.parquet"), parts.join("part-0-of-10000.parquet")).unwrap();
    // The largest split a part name may claim (MAX_SHARDS); beyond it the name itself is
    // refused (tests/cli_misuse.rs).
    let started = Instant::now();
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &["9999 of the 10000 parts are missing", "part 1, 2, 3, 4, 5, 6, 7, 8, …"],
    );
    assert!(started.elapsed() < Duration::from_secs(30));
}

#[test]
fn summarize_refuses_a_part_whose_unread_column_does_not_decode() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let part = out.join("instances").join("part-1-of-2.parquet");
    // Garble the first page header of an input column, which no summary reads.
    let reader = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&part).unwrap()).unwrap();
    let chunk = reader
        .metadata()
        .row_group(0)
        .columns()
        .iter()
        .find(|c| c.column_path().string().starts_with("in_"))
        .expect("an input column")
        .byte_range()
        .0 as usize;
    let mut bytes = std::fs::read(&part).unwrap();
    bytes[chunk..chunk + 16].fill(0xff);
    std::fs::write(&part, bytes).unwrap();
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["part-1-of-2.parquet"]);
    assert!(!out.join("summary.parquet").exists());
}

#[test]
fn summarize_refuses_a_study_id_that_is_not_its_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    for k in 0..2 {
        for sub in ["instances", "spectra"] {
            let p = out.join(sub).join(format!("part-{k}-of-2.parquet"));
            rewrite(
                &p,
                &p,
                |m| {
                    m.insert("drumdrive.study_id".into(), "0123456789abcdef".into());
                },
                same_rows,
            );
        }
    }
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &[
            "part-0-of-2.parquet",
            "drumdrive.study_id is 0123456789abcdef",
            "altered",
        ],
    );
}

#[test]
fn summarize_refuses_a_spectra_part_of_another_shard() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    let spectra = out.join("spectra");
    rewrite(
        &spectra.join("part-0-of-2.parquet"),
        &spectra.join("part-1-of-2.parquet"),
        same_meta,
        same_rows,
    );
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &["spectra/part-1-of-2.parquet", "drumdrive.shard is 0/2", "has 1/2"],
    );
}

/// Makes shard 1 of `out` look computed on a GPU in f32: both its parts, with a consistent
/// compute id.
fn as_if_gpu(out: &Path) {
    for sub in ["instances", "spectra"] {
        let p = out.join(sub).join("part-1-of-2.parquet");
        rewrite(
            &p,
            &p,
            |m| {
                m.insert("drumdrive.backend".into(), "gpu".into());
                m.insert("drumdrive.precision".into(), "f32".into());
                m.insert("drumdrive.adapter".into(), "test adapter".into());
                m.remove("drumdrive.compute_id");
                let id = ComputedBy::from_metadata(m).compute_id();
                m.insert("drumdrive.compute_id".into(), id);
            },
            same_rows,
        );
    }
}

#[test]
fn summarize_refuses_a_mix_of_backends_and_precisions_unless_allow_mixed() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    as_if_gpu(&out);
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &["part-1-of-2.parquet", "1/2 gpu f32", "0/2 cpu f64", "--allow-mixed"],
    );
    assert!(!out.join("summary.parquet").exists());

    drumdrive_ok(&["summarize", arg(&out), "--allow-mixed"]);
    for file in ["summary.parquet", "exceedance.parquet", "spectra.parquet"] {
        let m = meta(&out.join(file));
        assert_eq!(m["drumdrive.mixed"], "true", "{file}");
        assert_eq!(m["drumdrive.compute_id"], "mixed", "{file}");
        assert_eq!(m["drumdrive.backend"], "cpu+gpu", "{file}");
        assert_eq!(m["drumdrive.precision"], "f64+f32", "{file}");
        let parts = &m["drumdrive.mixed_parts"];
        assert!(
            parts.starts_with("0/2 cpu f64 (") && parts.contains("; 1/2 gpu f32 ("),
            "{parts}"
        );
    }
}

#[test]
fn every_file_carries_a_compute_id_and_unmixed_summaries_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let (s, out) = sharded(dir.path(), 2);
    drumdrive_ok(&["summarize", arg(&out)]);
    let part = meta(&out.join("instances").join("part-0-of-2.parquet"));
    let id = ComputedBy::from_metadata(&part).compute_id();
    assert_eq!(part["drumdrive.compute_id"], id);
    assert_eq!(id.len(), 16);
    for file in [
        "instances/part-1-of-2.parquet",
        "spectra/part-0-of-2.parquet",
        "summary.parquet",
        "exceedance.parquet",
        "spectra.parquet",
    ] {
        let m = meta(&out.join(file));
        assert_eq!(m["drumdrive.compute_id"], id, "{file}");
        assert_eq!(m["drumdrive.study_id"], part["drumdrive.study_id"], "{file}");
    }
    assert_eq!(meta(&out.join("summary.parquet"))["drumdrive.mixed"], "false");
    let one = dir.path().join("one");
    drumdrive_ok(&["run", arg(&s), "--out", arg(&one)]);
    assert_eq!(meta(&one.join("timeseries.parquet"))["drumdrive.compute_id"], id);
}

// ---- item 10: files ----

#[test]
fn two_studies_into_one_directory_do_not_share_a_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let seeds = [11, 12];
    let scenarios: Vec<PathBuf> = seeds
        .iter()
        .map(|&seed| scenario(dir.path(), &format!("s{seed}"), 48, 0.11, seed))
        .collect();
    // Both at once, long enough (seconds) to overlap.
    let children: Vec<_> = scenarios
        .iter()
        .map(|s| {
            Command::new(env!("CARGO_BIN_EXE_drumdrive"))
                .args(["study", arg(s), "--out", arg(&out), "--threads", "1"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let outputs: Vec<Output> = children.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
    let won: Vec<usize> = (0..2).filter(|&i| outputs[i].status.success()).collect();
    assert_eq!(won.len(), 1, "{:?}", outputs.iter().map(stderr).collect::<Vec<_>>());
    let (winner, loser) = (won[0], 1 - won[0]);
    assert_fails_saying(&outputs[loser], &["part-0-of-1.parquet", "already exists"]);
    assert_eq!(files(&out, true), Vec::<String>::new(), "no temporary file is left");
    // The files are the winner's alone, byte for byte as a study of it on its own writes them.
    let alone = dir.path().join("alone");
    study(&scenarios[winner], &alone, &["--threads", "1"]);
    let bytes = |dir: &Path, file: &str| std::fs::read(dir.join(file)).unwrap();
    for file in [
        "instances/part-0-of-1.parquet",
        "spectra/part-0-of-1.parquet",
        "summary.parquet",
        "exceedance.parquet",
        "spectra.parquet",
    ] {
        assert!(bytes(&out, file) == bytes(&alone, file), "{file} is not the winner's");
    }
}

/// Starts a long study into `out`, waits until its part's temporary file exists, sends
/// `signal` and returns the exit status.
fn interrupt_study(dir: &Path, out: &Path, signal: &str) -> std::process::ExitStatus {
    let s = scenario(dir, "long", 5000, 0.11, 3);
    let mut child = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(["study", arg(&s), "--out", arg(out), "--threads", "1", "--chunk", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while files(&out.join("instances"), true).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no temporary file appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "the study ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Let it integrate for a moment, writing into the temporary file.
    std::thread::sleep(Duration::from_millis(300));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait().unwrap()
}

#[test]
fn sigint_removes_the_temporary_files_and_leaves_no_part() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let status = interrupt_study(dir.path(), &out, "-INT");
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_eq!(files(&out, true), Vec::<String>::new());
    assert_eq!(files(&out, false), Vec::<String>::new());
}

#[test]
fn sigterm_removes_the_temporary_files_and_leaves_no_part() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let status = interrupt_study(dir.path(), &out, "-TERM");
    assert_eq!(status.code(), Some(143), "{status:?}");
    assert_eq!(files(&out, true), Vec::<String>::new());
    assert_eq!(files(&out, false), Vec::<String>::new());
}

#[test]
fn the_summary_set_is_written_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = sharded(dir.path(), 2);
    // exceedance.parquet cannot be written (a directory has its name): summary.parquet and
    // spectra.parquet must not appear either.
    std::fs::create_dir(out.join("exceedance.parquet")).unwrap();
    let o = summarize(&out, &[]);
    assert_fails_saying(&o, &["exceedance.parquet"]);
    assert!(!out.join("summary.parquet").exists());
    assert!(!out.join("spectra.parquet").exists());
    assert_eq!(files(&out, true), Vec::<String>::new());
}

#[test]
fn force_on_a_shard_removes_the_summaries_it_makes_stale() {
    let dir = tempfile::tempdir().unwrap();
    let (s, out) = sharded(dir.path(), 2);
    drumdrive_ok(&["summarize", arg(&out)]);
    assert!(out.join("summary.parquet").exists());
    study(&s, &out, &["--shard", "1/2", "--force"]);
    for stale in ["summary.parquet", "exceedance.parquet", "spectra.parquet"] {
        assert!(!out.join(stale).exists(), "{stale} survived a re-run shard");
    }
    assert!(out.join("instances").join("part-1-of-2.parquet").exists());
    assert!(out.join("spectra").join("part-1-of-2.parquet").exists());
    drumdrive_ok(&["summarize", arg(&out)]);
    assert!(out.join("summary.parquet").exists());
}

#[test]
fn a_forced_study_without_fatigue_removes_the_old_spectra() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let out = dir.path().join("out");
    study(&s, &out, &[]);
    assert!(out.join("spectra.parquet").exists());
    let text = std::fs::read_to_string(&s).unwrap();
    let plain = dir.path().join("plain.toml");
    std::fs::write(&plain, &text[..text.find("[fatigue]").unwrap()]).unwrap();
    study(&plain, &out, &["--force"]);
    assert!(!out.join("spectra.parquet").exists());
    assert!(!out.join("spectra").join("part-0-of-1.parquet").exists());
    assert!(out.join("summary.parquet").exists());
}

#[test]
fn a_leftover_spectra_part_needs_force_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let out = dir.path().join("out");
    study(&s, &out, &[]);
    std::fs::remove_file(out.join("instances").join("part-0-of-1.parquet")).unwrap();
    let o = drumdrive(&["study", arg(&s), "--out", arg(&out)]);
    assert_fails_saying(&o, &["spectra/part-0-of-1.parquet", "already exists", "--force"]);
    assert!(!out.join("instances").join("part-0-of-1.parquet").exists());
    study(&s, &out, &["--force"]);
    assert!(out.join("instances").join("part-0-of-1.parquet").exists());
}

/// A regular file at `dir/file`, so that `dir/file/sub` cannot be created.
fn blocked(dir: &Path) -> PathBuf {
    let file = dir.join("file");
    std::fs::write(&file, "not a directory").unwrap();
    file.join("sub")
}

#[test]
fn run_checks_that_it_can_create_its_output_before_it_integrates() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    // 60 s of integration (12 M steps): the check must come first.
    let text = std::fs::read_to_string(&s)
        .unwrap()
        .replace("t_end = 0.16", "t_end = 60.0")
        .replace("record_every = 1 ", "record_every = 10000 ");
    std::fs::write(&s, text).unwrap();
    let out = blocked(dir.path());
    let started = Instant::now();
    let o = drumdrive(&["run", arg(&s), "--out", arg(&out)]);
    assert_fails_saying(&o, &["cannot create the directory", arg(&out)]);
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "it integrated first: {:?}",
        started.elapsed()
    );
}

#[test]
fn errors_name_the_path_that_failed() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let out = blocked(dir.path());
    let o = drumdrive(&["study", arg(&s), "--out", arg(&out)]);
    assert_fails_saying(&o, &[&format!("`{}`", out.join("instances").display())]);
    // A part whose final name is taken by a directory is named, not its directory.
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("instances").join("part-0-of-1.parquet")).unwrap();
    let o = drumdrive(&["study", arg(&s), "--out", arg(&out), "--force"]);
    assert_fails_saying(&o, &[arg(&out.join("instances").join("part-0-of-1.parquet"))]);
    assert_eq!(files(&out, true), Vec::<String>::new());
}

#[test]
fn a_file_size_limit_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let out = dir.path().join("out");
    // 8 blocks of 512 bytes (dash) or 1 KiB (bash): far below the part's size.
    let o = Command::new("sh")
        .args([
            "-c",
            "ulimit -f 8 && exec \"$0\" \"$@\"",
            env!("CARGO_BIN_EXE_drumdrive"),
            "study",
            arg(&s),
            "--out",
            arg(&out),
        ])
        .output()
        .unwrap();
    assert_fails_saying(&o, &["part-0-of-1.parquet", "File too large"]);
    assert_eq!(files(&out, false), Vec::<String>::new(), "no partial visible file");
    assert_eq!(files(&out, true), Vec::<String>::new());
}

#[test]
fn a_shard_beyond_the_instances_is_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let out = dir.path().join("out");
    let o = drumdrive(&[
        "study",
        arg(&s),
        "--out",
        arg(&out),
        "--instances",
        "3",
        "--shard",
        "3/5",
    ]);
    assert_fails_saying(
        &o,
        &[
            "--shard 3/5",
            "the study has 3 instances",
            "shards 3–4 of 5 would hold none",
            "at most 3 shards",
        ],
    );
    assert!(!stderr(&o).contains("no table was written"));
    assert!(!out.exists(), "nothing is created");
}

#[cfg(feature = "gpu")]
#[test]
fn a_missing_adapter_says_no_gpu_adapter_found_and_how_to_get_one() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 12, 0.11, 7);
    let o = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args([
            "study",
            arg(&s),
            "--out",
            arg(&dir.path().join("out")),
            "--backend",
            "gpu",
        ])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let text = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    for part in [
        "no GPU adapter found",
        "wgpu lists none",
        "mesa-vulkan-drivers",
        "--backend cpu",
    ] {
        assert!(text.contains(part), "stderr lacks {part:?}:\n{text}");
    }
}

/// Whether wgpu lists an adapter (lavapipe in CI); without one, a notice, unless `CI` or
/// `DRUMDRIVE_REQUIRE_GPU=1` requires one.
#[cfg(feature = "gpu")]
fn gpu_present() -> bool {
    if !drumdrive::backends::gpu::list_adapters().is_empty() {
        return true;
    }
    let required = std::env::var_os("CI").is_some() || std::env::var("DRUMDRIVE_REQUIRE_GPU").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "a GPU adapter is required (CI or DRUMDRIVE_REQUIRE_GPU=1) and none was found"
    );
    eprintln!("skipping: no GPU adapter");
    false
}

#[cfg(feature = "gpu")]
#[test]
fn summarize_refuses_a_cpu_and_gpu_mix_unless_allow_mixed() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "s", 4, 0.105, 7);
    let out = dir.path().join("out");
    study(&s, &out, &["--shard", "0/2"]);
    study(&s, &out, &["--shard", "1/2", "--backend", "gpu"]);
    let o = summarize(&out, &[]);
    assert_fails_saying(
        &o,
        &["part-1-of-2.parquet", "1/2 gpu f32", "0/2 cpu f64", "--allow-mixed"],
    );
    assert!(!out.join("summary.parquet").exists());
    drumdrive_ok(&["summarize", arg(&out), "--allow-mixed"]);
    let m = meta(&out.join("summary.parquet"));
    assert_eq!(
        (m["drumdrive.mixed"].as_str(), m["drumdrive.backend"].as_str()),
        ("true", "cpu+gpu")
    );
    let gpu = meta(&out.join("instances").join("part-1-of-2.parquet"));
    assert!(m["drumdrive.mixed_parts"].contains(&gpu["drumdrive.compute_id"]));
}
