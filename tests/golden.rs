//! Golden fixtures: the command-line outputs as they were before the architecture refactor, so
//! that the refactor can prove it changed nothing.
//!
//! Each case runs the release binary into a temporary directory and compares what it wrote with
//! `tests/golden/<case>/`:
//!
//! - the set of files written (paths relative to the output directory) is the fixture's: no file
//!   lost, renamed or added;
//! - each file's decoded Arrow data are the fixture's: the fields (names, types, nullability,
//!   order) and every cell, nulls included, floats bit for bit (`f64::to_bits`: a NaN equals the
//!   same NaN, 0.0 differs from −0.0);
//! - every key of the fixture's Parquet key-value metadata is still there with the same value
//!   (`drumdrive.study_id`, `drumdrive.scenario` and `ARROW:schema` included), except that the
//!   values of `drumdrive.version` and `drumdrive.git_commit` change with every build and are not
//!   compared. Keys the fixture lacks (the refactor adds e.g. `drumdrive.schema_version` and
//!   `drumdrive.compute_id`) are allowed. The CPU computes in lanes of [`LANES`] instances
//!   everywhere, so that `drumdrive.compute_id` (which hashes the width) is machine-independent.
//!
//! The Parquet layout (row groups, pages, compression) is not compared: rows are compared in file
//! order across all row groups. Every check can fail: flipping one bit of a fixture (a value, or
//! the file so that it no longer decodes), renaming or deleting a fixture file, or changing a
//! fixture's metadata value fails its case.
//!
//! The cases: `study-<scenario>`, a study of [`INSTANCES`] instances over the window
//! [`T_FROM`]–[`T_TO`] s for every shipped `scenarios/*.toml` (a `[study]` keeps its tolerances,
//! errors, inclusions and thresholds; the paper scenarios get a plain one appended; the
//! subset study of seam-rare runs two levels of [`SUBSET_SAMPLES`] samples);
//! `summarize-gpu-validate`, that study split into two shards and summarised; `run-gpu-validate`,
//! a plain run of 20 ms with its time series and spectra. The window starts 0.1 s in, so that
//! the 0.1 s steady reference before it (MODEL.md §9) is whole; it holds the pulse of
//! gpu-validate at 0.11–0.13 s and the drawn inclusions of seam-inclusions.
//!
//! Regenerate with `DRUMDRIVE_BLESS=1 cargo test --release --test golden`: each case then
//! replaces its fixture directory with what it wrote, and compares nothing. Bless only from a
//! commit whose outputs are the reference.
//!
//! The test uses the binary and the files alone, none of the library's API, so that it compiles
//! unchanged across the refactor.

use arrow::array::{Array, AsArray};
use arrow::datatypes::{DataType, Fields, Float64Type, Int64Type};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Instances of every study case.
const INSTANCES: &str = "32";
/// Start of every study case's window, s.
const T_FROM: &str = "0.1";
/// End of every study case's window, s.
const T_TO: &str = "0.15";
/// Samples per level of the subset study case (two levels: 20 + 18 evaluations).
const SUBSET_SAMPLES: &str = "20";
/// The seed of the `[study]` appended to scenarios without one.
const APPENDED_SEED: &str = "20250601";

/// Every case, one fixture directory each.
const CASES: [&str; 10] = [
    "study-gpu-validate",
    "study-paper-dynamic",
    "study-paper-dynamic-loaded",
    "study-paper-dynamic-mean-stiffness",
    "study-paper-steady",
    "study-paper-steady-mean-stiffness",
    "study-seam-inclusions",
    "study-seam-rare",
    "summarize-gpu-validate",
    "run-gpu-validate",
];

/// Metadata keys whose values change with every build: present, but their values not compared.
const BUILD_KEYS: [&str; 2] = ["drumdrive.version", "drumdrive.git_commit"];

/// The CPU's lane width for every case (`DRUMDRIVE_CPU_LANES`): it enters
/// `drumdrive.compute_id`, and the width a machine picks by itself depends on its CPU. The rows
/// are the same for every width (`tests/lanes.rs`); 4 runs on any CPU.
const LANES: &str = "4";

#[test]
fn golden_study_gpu_validate() {
    golden_study("gpu-validate");
}

#[test]
fn golden_study_paper_dynamic() {
    golden_study("paper-dynamic");
}

#[test]
fn golden_study_paper_dynamic_loaded() {
    golden_study("paper-dynamic-loaded");
}

#[test]
fn golden_study_paper_dynamic_mean_stiffness() {
    golden_study("paper-dynamic-mean-stiffness");
}

#[test]
fn golden_study_paper_steady() {
    golden_study("paper-steady");
}

#[test]
fn golden_study_paper_steady_mean_stiffness() {
    golden_study("paper-steady-mean-stiffness");
}

/// The subset study of seam-rare with [`SUBSET_SAMPLES`] samples a level and two levels.
#[test]
fn golden_study_seam_rare() {
    golden_study("seam-rare");
}

#[test]
fn golden_study_seam_inclusions() {
    golden_study("seam-inclusions");
}

/// `study --shard 0/2`, `study --shard 1/2`, then `summarize`: parts, spectra parts, summaries
/// and the merged spectra.
#[test]
fn golden_summarize_gpu_validate_two_shards() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "gpu-validate.toml", &study_text("gpu-validate"));
    let out = dir.path().join("out");
    for shard in ["0/2", "1/2"] {
        drumdrive(&["study", arg(&scenario), "--out", arg(&out), "--shard", shard]);
    }
    drumdrive(&["summarize", arg(&out)]);
    golden("summarize-gpu-validate", &out);
}

/// `run` of gpu-validate for 20 ms, every 20th step recorded: `timeseries.parquet` and
/// `spectra.parquet`.
#[test]
fn golden_run_gpu_validate() {
    let text = shipped("gpu-validate");
    let text = set_key(&text, "run", "t_end", "0.02");
    let text = set_key(&text, "run", "record_every", "20");
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "gpu-validate.toml", &text);
    let out = dir.path().join("out");
    drumdrive(&["run", arg(&scenario), "--out", arg(&out)]);
    golden("run-gpu-validate", &out);
}

/// Every shipped scenario has its study case, and every fixture directory is a case (none
/// left behind by a removed one). Not checked while blessing, when the directories are being
/// written.
#[test]
fn golden_cases_cover_every_shipped_scenario() {
    if blessing() {
        return;
    }
    let cases: BTreeSet<String> = CASES.iter().map(|c| c.to_string()).collect();
    for path in files_in(&root().join("scenarios")) {
        let stem = path.strip_suffix(".toml").unwrap_or(&path);
        assert!(
            cases.contains(&format!("study-{stem}")),
            "scenarios/{path} has no golden study case"
        );
    }
    let dirs: BTreeSet<String> = std::fs::read_dir(golden_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(dirs, cases, "fixture directories in tests/golden");
}

/// `drumdrive study` of the shipped scenario `name` as [`study_text`] makes it.
fn golden_study(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), &format!("{name}.toml"), &study_text(name));
    let out = dir.path().join("out");
    drumdrive(&["study", arg(&scenario), "--out", arg(&out)]);
    golden(&format!("study-{name}"), &out);
}

/// The shipped scenario `name` with [`INSTANCES`] instances over [`T_FROM`]–[`T_TO`]: its own
/// `[study]` with those three values replaced, or, without one, a `[study]` appended with
/// [`APPENDED_SEED`] and the random design.
fn study_text(name: &str) -> String {
    let text = shipped(name);
    if !text.lines().any(|l| l.trim_start().starts_with("[study]")) {
        return format!(
            "{text}\n[study]\ninstances = {INSTANCES}\nseed = {APPENDED_SEED}\ndesign = \"random\"\n\
             t_from = {T_FROM}\nt_to = {T_TO}\n"
        );
    }
    let text = set_key(&text, "study", "t_from", T_FROM);
    let text = set_key(&text, "study", "t_to", T_TO);
    if text.contains("[study.subset]") {
        // A subset study has no instance count: its levels decide the evaluations.
        let text = set_key(&text, "study.subset", "samples_per_level", SUBSET_SAMPLES);
        let text = set_key(&text, "study.subset", "max_levels", "2");
        return set_key(&text, "study.subset", "runs", "1");
    }
    set_key(&text, "study", "instances", INSTANCES)
}

/// The text of `scenarios/<name>.toml`.
fn shipped(name: &str) -> String {
    std::fs::read_to_string(root().join("scenarios").join(format!("{name}.toml"))).unwrap()
}

/// `text` with the line `key = …` of the table `[section]` replaced by `key = value` (its
/// comment dropped); exactly one such line must exist.
fn set_key(text: &str, section: &str, key: &str, value: &str) -> String {
    let header = format!("[{section}]");
    let mut current = String::new();
    let mut replaced = 0;
    let mut lines = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            current = trimmed.split('#').next().unwrap_or_default().trim().to_string();
        }
        let is_key = trimmed.split_once('=').is_some_and(|(k, _)| k.trim() == key);
        if current == header && is_key {
            lines.push(format!("{key} = {value}"));
            replaced += 1;
        } else {
            lines.push(line.to_string());
        }
    }
    assert_eq!(replaced, 1, "lines `{key} = …` in [{section}]");
    lines.join("\n") + "\n"
}

/// Writes `text` to `dir/name` and returns the path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A path as a command-line argument.
fn arg(path: &Path) -> &str {
    path.to_str().expect("temporary paths are UTF-8")
}

/// Runs the `drumdrive` binary with `args`, which must succeed (its output in the message if
/// not).
fn drumdrive(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(args)
        .env("DRUMDRIVE_CPU_LANES", LANES)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "drumdrive {args:?}:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The package root.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `tests/golden`.
fn golden_dir() -> PathBuf {
    root().join("tests").join("golden")
}

/// Whether `DRUMDRIVE_BLESS=1`.
fn blessing() -> bool {
    std::env::var_os("DRUMDRIVE_BLESS").is_some_and(|v| v == "1")
}

/// Compares the output directory `out` with the fixtures of `case`, or replaces them with it
/// when blessing.
fn golden(case: &str, out: &Path) {
    let fixture = golden_dir().join(case);
    if blessing() {
        bless(&fixture, out);
        return;
    }
    let expected = files_in(&fixture);
    assert_eq!(files_in(out), expected, "{case}: the files written");
    for rel in &expected {
        let what = format!("{case}/{rel}");
        assert_same(&what, &decode(&fixture.join(rel)), &decode(&out.join(rel)));
    }
}

/// Replaces the directory `fixture` with a copy of the files in `out`.
fn bless(fixture: &Path, out: &Path) {
    if fixture.exists() {
        std::fs::remove_dir_all(fixture).unwrap();
    }
    for rel in files_in(out) {
        let target = fixture.join(&rel);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(out.join(&rel), target).unwrap();
    }
}

/// The files under `dir`, as paths relative to it with `/` separators.
fn files_in(dir: &Path) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    collect_files(dir, "", &mut found);
    found
}

/// Adds the files under `dir` to `found`, each as `prefix` followed by its path below `dir`.
fn collect_files(dir: &Path, prefix: &str, found: &mut BTreeSet<String>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let entry = entry.unwrap();
        let name = format!("{prefix}{}", entry.file_name().into_string().unwrap());
        if entry.file_type().unwrap().is_dir() {
            collect_files(&entry.path(), &format!("{name}/"), found);
        } else {
            found.insert(name);
        }
    }
}

/// A Parquet file decoded: its fields, its columns' cells (all row groups in order) and its
/// footer's key-value metadata.
struct Decoded {
    fields: Fields,
    columns: Vec<Vec<Cell>>,
    metadata: BTreeMap<String, Option<String>>,
}

/// One value, compared exactly.
#[derive(Debug, PartialEq)]
enum Cell {
    Null,
    Bool(bool),
    I64(i64),
    F64(Bits),
    Utf8(String),
    List(Vec<Cell>),
}

/// An f64 by its bit pattern.
#[derive(PartialEq)]
struct Bits(u64);

impl fmt::Debug for Bits {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{:e} ({:#018x})", f64::from_bits(self.0), self.0)
    }
}

/// Reads the Parquet file at `path`.
fn decode(path: &Path) -> Decoded {
    let file = std::fs::File::open(path).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let metadata = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .map(|kv| (kv.key.clone(), kv.value.clone()))
        .collect();
    // The schema's own metadata repeats the footer's; only the fields are compared here.
    let fields = builder.schema().fields().clone();
    let mut columns: Vec<Vec<Cell>> = fields.iter().map(|_| Vec::new()).collect();
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for (column, array) in columns.iter_mut().zip(batch.columns()) {
            column.extend((0..array.len()).map(|row| cell(array.as_ref(), row)));
        }
    }
    Decoded {
        fields,
        columns,
        metadata,
    }
}

/// The value at `row` of `array`.
fn cell(array: &dyn Array, row: usize) -> Cell {
    if array.is_null(row) {
        return Cell::Null;
    }
    match array.data_type() {
        DataType::Boolean => Cell::Bool(array.as_boolean().value(row)),
        DataType::Int64 => Cell::I64(array.as_primitive::<Int64Type>().value(row)),
        DataType::Float64 => Cell::F64(Bits(array.as_primitive::<Float64Type>().value(row).to_bits())),
        DataType::Utf8 => Cell::Utf8(array.as_string::<i32>().value(row).to_string()),
        DataType::List(_) => {
            let items = array.as_list::<i32>().value(row);
            Cell::List((0..items.len()).map(|k| cell(items.as_ref(), k)).collect())
        }
        other => panic!("the golden comparison has no rule for {other} columns"),
    }
}

/// Asserts that `now` holds the fixture's fields, cells and metadata (see the module doc).
fn assert_same(what: &str, fixture: &Decoded, now: &Decoded) {
    assert_eq!(now.fields, fixture.fields, "{what}: fields");
    for ((field, expected), found) in fixture.fields.iter().zip(&fixture.columns).zip(&now.columns) {
        let column = field.name();
        assert_eq!(found.len(), expected.len(), "{what}: rows of column {column}");
        if let Some(row) = (0..expected.len()).find(|&r| found[r] != expected[r]) {
            panic!(
                "{what}: column {column}, row {row}: {:?}, the fixture has {:?}",
                found[row], expected[row]
            );
        }
    }
    for (key, value) in &fixture.metadata {
        let found = now.metadata.get(key);
        assert!(found.is_some(), "{what}: metadata key {key} is gone");
        if !BUILD_KEYS.contains(&key.as_str()) {
            assert_eq!(found, Some(value), "{what}: metadata {key}");
        }
    }
}
