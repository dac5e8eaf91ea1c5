//! Designs from outside (issue 13 item 3): `drumdrive study SCENARIO --design FILE` places
//! instance i's toleranced parameters at row i of FILE, a Parquet or CSV table written by
//! SALib, OpenTURNS, UQpy or any other design tool.
//!
//! - **Columns.** Each column is a dotted parameter path that `[study.tolerances]` could
//!   take (a real parameter set in the scenario, not one `[study.errors]` draws per tooth).
//!   An optional `instance` column numbers the rows 0 … n − 1 in any order; without it,
//!   row i is instance i.
//! - **Values.** They are used as they are: finite, and in the parameter's physical range.
//! - **The other inputs.** The scenario's own tolerances on other paths, its tooth errors
//!   and its inclusions are drawn for instance i as under `random`; a tolerance on a path
//!   the file gives is superseded by the file.
//! - **Identity.** The file's name, FNV-1a 64 hash and columns enter the resolved scenario
//!   (`[study.design_file]`) and so the study id.
//!
//! CSV: a header of column names (optionally in double quotes), then one line of numbers
//! per row, separated by commas; blank lines are skipped.

use crate::output::parquet::read_table;
use crate::sampling::philox::fnv1a64;
use crate::scenario::study::DesignFileKey;
use crate::scenario::{design_column_rule, design_value_rule, Scenario};
use std::path::Path;

/// An outside design: per instance (row, in instance order) the values of `key.columns`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignTable {
    pub key: DesignFileKey,
    pub rows: Vec<Vec<f64>>,
}

/// Why an outside design cannot be used; the message names the file, and the row (0-based,
/// the instance it places) and column where one is at fault.
#[derive(Debug, thiserror::Error)]
#[error("--design {file}: {message}")]
pub struct DesignError {
    pub file: String,
    pub message: String,
}

/// The name of the optional instance column.
pub const INSTANCE_COLUMN: &str = "instance";

impl DesignTable {
    /// Reads `path` (`.parquet` or `.csv`) and checks it against `scenario`'s study.
    pub fn read(path: &Path, scenario: &Scenario) -> Result<DesignTable, DesignError> {
        let file = path.display().to_string();
        let fail = |message: String| DesignError {
            file: file.clone(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read it: {e}")))?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let (names, columns) = match ext.as_str() {
            "parquet" => parquet_columns(path).map_err(fail)?,
            "csv" => csv_columns(&String::from_utf8_lossy(&bytes)).map_err(fail)?,
            _ => return Err(fail("allowed: a .parquet or .csv file".into())),
        };
        let table = checked(names, columns, scenario).map_err(fail)?;
        Ok(DesignTable {
            key: DesignFileKey {
                file: path
                    .file_name()
                    .map_or(file.clone(), |n| n.to_string_lossy().into_owned()),
                fnv1a64: format!("{:016x}", fnv1a64(&bytes)),
                columns: table.0,
            },
            rows: table.1,
        })
    }

    /// Column of parameter `path`, if the design gives it.
    pub fn column_of(&self, path: &str) -> Option<usize> {
        self.key.columns.iter().position(|c| c == path)
    }
}

/// The columns of a Parquet design as f64 (int64 widened); nulls are refused.
fn parquet_columns(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let t = read_table(path).map_err(|e| e.to_string())?;
    let names: Vec<String> = t.column_names().iter().map(|s| s.to_string()).collect();
    let mut columns = Vec::with_capacity(names.len());
    for name in &names {
        let values: Vec<Option<f64>> = match t.opt_f64_column(name) {
            Ok(v) => v,
            Err(_) => match t.opt_i64_column(name) {
                Ok(v) => v.iter().map(|x| x.map(|x| x as f64)).collect(),
                Err(_) => return Err(format!("column {name:?}: allowed: float64 or int64 values")),
            },
        };
        let values = values
            .iter()
            .enumerate()
            .map(|(row, v)| v.ok_or_else(|| format!("row {row}, column {name:?}: null; allowed: a number")))
            .collect::<Result<Vec<f64>, String>>()?;
        columns.push(values);
    }
    Ok((names, columns))
}

/// The columns of a CSV design.
fn csv_columns(text: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let header = lines
        .next()
        .ok_or("the file is empty: allowed: a header line of column names, then rows")?;
    let names: Vec<String> = header
        .split(',')
        .map(|n| n.trim().trim_matches('"').to_string())
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    for (row, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(format!(
                "row {row}: {} values, the header names {} columns",
                fields.len(),
                names.len()
            ));
        }
        for (c, field) in fields.iter().enumerate() {
            let value = field
                .parse::<f64>()
                .map_err(|_| format!("row {row}, column {:?}: {field:?} is not a number", names[c]))?;
            columns[c].push(value);
        }
    }
    Ok((names, columns))
}

/// The parameter columns and the rows in instance order, checked against `scenario`.
fn checked(
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    scenario: &Scenario,
) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let study = scenario.study().ok_or("the scenario has no [study] section")?;
    let n = columns.first().map_or(0, Vec::len);
    if n == 0 {
        return Err("it has no rows: allowed: one row per instance".into());
    }
    let mut seen = std::collections::BTreeSet::new();
    for name in &names {
        if !seen.insert(name) {
            return Err(format!("column {name:?} appears twice"));
        }
    }
    // Instance order: by the instance column, which must number the rows 0 … n − 1.
    let mut order: Vec<usize> = (0..n).collect();
    if let Some(c) = names.iter().position(|n| n == INSTANCE_COLUMN) {
        let mut place = vec![None; n];
        for (row, &v) in columns[c].iter().enumerate() {
            let i = v as usize;
            if v.fract() != 0.0 || v < 0.0 || i >= n || place[i].is_some() {
                return Err(format!(
                    "row {row}, column \"instance\": {v} is not a free instance number; allowed: \
                     each of 0 … {} once",
                    n - 1
                ));
            }
            place[i] = Some(row);
        }
        order = place.into_iter().map(|r| r.expect("every instance placed")).collect();
    }
    let params: Vec<usize> = (0..names.len()).filter(|&c| names[c] != INSTANCE_COLUMN).collect();
    if params.is_empty() {
        return Err("it has no parameter column: allowed: dotted parameter paths such as \"load.m0\"".into());
    }
    for &c in &params {
        design_column_rule(&scenario.design(), &names[c], study.errors.as_ref())
            .map_err(|rule| format!("column {:?}: {rule}", names[c]))?;
        for (row, &v) in columns[c].iter().enumerate() {
            design_value_rule(&names[c], v).map_err(|rule| format!("row {row}, column {:?}: {v} {rule}", names[c]))?;
        }
    }
    let rows = order
        .iter()
        .map(|&row| params.iter().map(|&c| columns[c][row]).collect())
        .collect();
    Ok((params.iter().map(|&c| names[c].clone()).collect(), rows))
}
