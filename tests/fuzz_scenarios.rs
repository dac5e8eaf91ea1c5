//! Issue 10: a seeded scenario fuzz. The shipped scenarios are mutated field by field (types,
//! signs, magnitudes 1e±300, NaN and infinities, zeros, arrays, extra array elements, missing
//! and unknown keys), the cost is clamped (at most 4 instances, a run or window of at most
//! 2 ms after at most 2 ms of lead-in) so that accepted mutants run quickly, and every mutant
//! goes through the release binary (`run`, `study` or `modes`). Whatever a mutant says:
//!
//! - the exit code is 0 or 1: never a panic (101), an abort or a signal;
//! - on error, the output directory holds no visible file;
//! - if accepted, every number in the time series is finite, and every study row has a fate
//!   and finite statistics where it has any.
//!
//! `DRUMDRIVE_FUZZ_SEED` picks another seed and `DRUMDRIVE_FUZZ_MUTANTS` another count
//! (default 2000); the counts found are printed (`--nocapture`).

mod common;

use drumdrive::output::parquet::read_table;
use std::path::Path;
use std::sync::Mutex;
use toml::Value;

const SCENARIOS: [&str; 7] = [
    "gpu-validate",
    "paper-dynamic-loaded",
    "paper-dynamic-mean-stiffness",
    "paper-dynamic",
    "paper-steady-mean-stiffness",
    "paper-steady",
    "seam-inclusions",
];

/// A small counter-based generator (splitmix64): the same seed gives the same mutants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// One step of a path into a TOML document: a key (which may hold dots, as the quoted
/// tolerance keys do) or an index into an array of tables.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// The paths of every leaf of `v`, each ending in a key.
fn leaves(v: &Value, prefix: &[Step], out: &mut Vec<Vec<Step>>) {
    let with = |s: Step| [prefix, &[s]].concat();
    match v {
        Value::Table(t) => t.iter().for_each(|(k, x)| leaves(x, &with(Step::Key(k.clone())), out)),
        Value::Array(a) if a.iter().any(|x| x.is_table()) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, &with(Step::Index(i)), out);
            }
        }
        _ => out.push(prefix.to_vec()),
    }
}

/// The parent table of the leaf at `path` in `v` and its key; `None` if it is not there.
fn parent<'a>(v: &'a mut Value, path: &[Step]) -> Option<(&'a mut toml::Table, String)> {
    let (Step::Key(last), parents) = path.split_last()? else {
        return None;
    };
    let mut at = v;
    for s in parents {
        at = match s {
            Step::Key(k) => at.get_mut(k.as_str())?,
            Step::Index(i) => at.get_mut(*i)?,
        };
    }
    Some((at.as_table_mut()?, last.clone()))
}

/// One mutation of the leaf `key` of `table` (the description for the failure message).
fn mutate(table: &mut toml::Table, key: &str, rng: &mut Rng) -> String {
    let old = table.get(key).cloned();
    let number = old
        .as_ref()
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
    let new = match rng.below(16) {
        0 => Value::String("fuzz".into()),
        1 => Value::Boolean(true),
        2 => Value::Integer(-1),
        3 => Value::Integer(i64::MAX),
        4 => Value::Float(f64::NAN),
        5 => Value::Float(f64::INFINITY),
        6 => Value::Float(-f64::INFINITY),
        7 => Value::Float(0.0),
        8 => Value::Float(-number.unwrap_or(1.0)),
        9 => Value::Float(number.unwrap_or(1.0) * 1e300),
        10 => Value::Float(number.unwrap_or(1.0) * 1e-300),
        11 => Value::Float(number.unwrap_or(1.0) * [1e3, 1e-3, 10.0, 0.1][rng.below(4)]),
        12 => Value::Array(vec![Value::Float(1.0), Value::Float(f64::NAN), Value::Float(7.0)]),
        13 => match old.clone() {
            Some(Value::Array(mut a)) => {
                a.push(a.first().cloned().unwrap_or(Value::Float(7.0)));
                Value::Array(a)
            }
            _ => Value::Array(vec![]),
        },
        14 => {
            table.remove(key);
            return format!("{key} removed");
        }
        _ => {
            table.insert(format!("{key}_fuzz"), Value::Float(1.0));
            return format!("{key}_fuzz added");
        }
    };
    let text = new.to_string();
    table.insert(key.to_string(), new);
    format!(
        "{key} = {text} (was {})",
        old.map_or("absent".into(), |v| v.to_string())
    )
}

/// Caps a number at `section.key` to `max` (the cost clamp).
fn clamp(v: &mut Value, section: &str, key: &str, max: f64) {
    let path = [Step::Key(section.into()), Step::Key(key.into())];
    let Some((table, key)) = parent(v, &path) else { return };
    match table.get(&key) {
        Some(Value::Float(x)) if x.is_finite() && *x > max => {
            table.insert(key, Value::Float(max));
        }
        Some(Value::Integer(i)) if (*i as f64) > max => {
            table.insert(key, Value::Integer(max as i64));
        }
        _ => {}
    }
}

/// Every file name under `dir` that does not start with a dot, recursively.
fn visible_files(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_dir() {
            out.extend(visible_files(&e.path()).into_iter().map(|f| format!("{name}/{f}")));
        } else if !name.starts_with('.') {
            out.push(name);
        }
    }
    out
}

/// What the fuzz found.
#[derive(Default, Debug)]
struct Found {
    tried: u64,
    accepted: u64,
    refused: u64,
    runs: u64,
    studies: u64,
    rows: u64,
}

/// Checks the files of an accepted mutant: finite time series, rows with fates.
fn check_accepted(out: &Path, command: &str, what: &str, found: &Mutex<Found>) {
    if command == "run" {
        let series = read_table(&out.join("timeseries.parquet")).unwrap_or_else(|e| panic!("{what}: {e}"));
        for name in series.column_names() {
            let values = series.f64_column(name).unwrap();
            assert!(values.iter().all(|x| x.is_finite()), "{what}: {name} is not finite");
        }
        found.lock().unwrap().runs += 1;
    } else if command == "study" {
        let rows = read_table(&out.join("instances/part-0-of-1.parquet")).unwrap_or_else(|e| panic!("{what}: {e}"));
        let fates = rows.utf8_column("fate").unwrap();
        assert!(
            !fates.is_empty() && fates.iter().all(|f| !f.is_empty()),
            "{what}: fates {fates:?}"
        );
        for name in ["peak_sp_force_n", "min_motor_speed_rad_s", "motor_speed_drop_rad_s"] {
            let values = rows.opt_f64_column(name).unwrap();
            assert!(
                values.iter().flatten().all(|x| x.is_finite()),
                "{what}: {name} is not finite"
            );
        }
        let mut f = found.lock().unwrap();
        f.studies += 1;
        f.rows += fates.len() as u64;
    }
}

/// Mutant `k` of the seed: a mutated shipped scenario, clamped, run through one command.
fn one_mutant(k: u64, seed: u64, dir: &Path, found: &Mutex<Found>) {
    let mut rng = Rng(seed ^ k.wrapping_mul(0xA24B_AED4_963E_E407));
    let name = SCENARIOS[rng.below(SCENARIOS.len())];
    let text = std::fs::read_to_string(format!("scenarios/{name}.toml")).unwrap();
    let mut doc: Value = toml::from_str(&text).unwrap();
    let mut paths = Vec::new();
    leaves(&doc, &[], &mut paths);
    let path = paths[rng.below(paths.len())].clone();
    let (table, key) = parent(&mut doc, &path).expect("a leaf has a parent");
    let change = format!("{path:?}: {}", mutate(table, &key, &mut rng));
    for (section, key, max) in [
        ("run", "t_end", 0.002),
        ("study", "instances", 4.0),
        ("study", "t_from", 0.002),
        ("study", "t_to", 0.004),
    ] {
        clamp(&mut doc, section, key, max);
    }
    let mutant = toml::to_string(&doc).unwrap();
    let file = dir.join(format!("m{k}.toml"));
    std::fs::write(&file, &mutant).unwrap();
    let out = dir.join(format!("out{k}"));
    let has_study = doc.get("study").is_some();
    let command = match rng.below(5) {
        0 => "modes",
        1 | 2 if has_study => "study",
        _ => "run",
    };
    let (file_s, out_s) = (file.to_str().unwrap(), out.to_str().unwrap());
    let args: Vec<&str> = match command {
        "modes" => vec!["modes", file_s],
        c => vec![c, file_s, "--out", out_s],
    };
    let r = common::drumdrive(&args);
    let what = format!("mutant {k} of seed {seed} ({name}: {change}), drumdrive {command}");
    let stderr = String::from_utf8_lossy(&r.stderr);
    match r.status.code() {
        Some(0) => {
            check_accepted(&out, command, &what, found);
            found.lock().unwrap().accepted += 1;
        }
        Some(1) => {
            let left = visible_files(&out);
            assert!(left.is_empty(), "{what}: refused but left {left:?}\n{stderr}");
            assert!(stderr.contains("error: "), "{what}: {stderr}");
            found.lock().unwrap().refused += 1;
        }
        code => panic!("{what}: exit {code:?} (a panic, abort or signal)\n{stderr}"),
    }
    found.lock().unwrap().tried += 1;
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&file);
}

#[test]
fn two_thousand_mutated_scenarios_exit_0_or_1_and_leave_nothing_on_error() {
    let seed: u64 = std::env::var("DRUMDRIVE_FUZZ_SEED").map_or(20261218, |s| s.parse().expect("a whole number"));
    let mutants: u64 = std::env::var("DRUMDRIVE_FUZZ_MUTANTS").map_or(2000, |s| s.parse().expect("a whole number"));
    let dir = tempfile::tempdir().unwrap();
    let found = Mutex::new(Found::default());
    let next = Mutex::new(0u64);
    let start = std::time::Instant::now();
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = {
                    let mut n = next.lock().unwrap();
                    *n += 1;
                    *n - 1
                };
                if k >= mutants {
                    break;
                }
                one_mutant(k, seed, dir.path(), &found);
            });
        }
    });
    let f = found.into_inner().unwrap();
    eprintln!("fuzz seed {seed}: {f:?} in {:.1} s", start.elapsed().as_secs_f64());
    assert_eq!(f.tried, mutants);
    assert_eq!(f.accepted + f.refused, mutants);
    // The mutations must exercise both sides: most are refused, some still run.
    assert!(f.refused > mutants / 2 && f.runs > 0 && f.studies > 0, "{f:?}");
}
