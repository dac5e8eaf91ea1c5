//! `drumdrive report DIR`: figures of what `run` or `study` wrote into DIR, a page that shows
//! them with the tables, the scenario and the provenance (`DIR/report.html`), and a manifest
//! of the figures (`DIR/report.json`).
//!
//! - A run's directory (`timeseries.parquet`): the paper's figures (module `run`), with a second
//!   run overlaid by `--compare`.
//! - A study's directory (`instances/part-*.parquet`): histograms and exceedance curves of the
//!   peak forces and speed drops with the thresholds, the rank correlations, and a subset
//!   study's level thresholds (module `study`).
//!
//! The figures go to `DIR/figures/<name>.png` (or `.svg`), [`plot::WIDTH`] × [`plot::HEIGHT`]
//! px. Every file is written under a temporary name and the set is committed whole
//! ([`crate::output::files::commit`]); figures of an earlier report that this one does not
//! write are removed, so `figures/` holds what `report.json` lists.

pub mod campbell;
mod fatigue_maps;
pub mod html;
pub mod manifest;
pub mod plot;
mod run;
mod sensitivity;
pub mod spectrum;
mod stopping;
mod study;

use crate::output::files::{commit, Staged};
use crate::output::parquet::{OutputError, ReadTable};
use crate::scenario::{Scenario, ScenarioError};
use manifest::FigureEntry;
pub use plot::Format;
use plot::{render, Chart};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a report could not be made; every message names the file or directory.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// DIR is not an output directory of `run` or `study`.
    #[error("report {}: {} holds neither timeseries.parquet nor instances/part-*.parquet", dir.display(), dir.display())]
    NothingToReport { dir: PathBuf },
    /// `--compare` names a directory of another kind than DIR, or one without outputs.
    #[error("report --compare {}: {reason}", dir.display())]
    Compare { dir: PathBuf, reason: String },
    /// A file lacks a key-value metadata entry it needs.
    #[error("{}: no key-value metadata {key}", path.display())]
    MissingMetadata { path: PathBuf, key: &'static str },
    /// The scenario text in a file's metadata does not read.
    #[error("{}: drumdrive.scenario: {source}", path.display())]
    Scenario { path: PathBuf, source: Box<ScenarioError> },
    /// A column a figure needs is absent.
    #[error("{}: no column {column}", path.display())]
    MissingColumn { path: PathBuf, column: String },
    /// plotters failed to draw a figure.
    #[error("cannot draw {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    /// A file or directory could not be read or written.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// A study's `instances/` holds a part whose name is not canonical, or cannot be listed.
    #[error(transparent)]
    Dir(#[from] crate::study::directory::DirError),
    /// A Parquet file could not be read, or an output file not placed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// One figure to draw (its title is the chart's).
struct Figure {
    /// The file name without the extension, e.g. `motor_speed`.
    name: String,
    /// What it shows, a phrase for the manifest and the page.
    shows: String,
    chart: Chart,
}

/// What a directory's report shows.
struct Contents {
    /// `run` or `study`.
    kind: &'static str,
    figures: Vec<Figure>,
    /// The key-value metadata of the directory's main file (the scenario text included).
    metadata: BTreeMap<String, String>,
    /// The tables of the page, each under its heading.
    tables: Vec<(String, ReadTable)>,
}

/// Writes the report of `dir` (with the run in `compare` overlaid) in `format`: the figures,
/// `report.html` and `report.json`. Returns the figures written.
pub fn report(dir: &Path, compare: Option<&Path>, format: Format) -> Result<Vec<FigureEntry>, ReportError> {
    let contents = if dir.join("timeseries.parquet").is_file() {
        run::contents(dir, compare)?
    } else if !study::parts(dir)?.is_empty() {
        if let Some(other) = compare {
            if study::parts(other)?.is_empty() {
                return Err(ReportError::Compare {
                    dir: other.to_owned(),
                    reason: format!(
                        "{} is a study and {} holds no instances/part-*.parquet",
                        dir.display(),
                        other.display()
                    ),
                });
            }
        }
        study::contents(dir, compare)?
    } else {
        return Err(ReportError::NothingToReport { dir: dir.to_owned() });
    };
    let figures_dir = dir.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|source| ReportError::Io {
        action: "create",
        path: figures_dir.clone(),
        source,
    })?;
    let mut staged = Vec::new();
    let mut entries = Vec::new();
    for figure in &contents.figures {
        let file = format!("figures/{}.{}", figure.name, format.extension());
        let path = dir.join(&file);
        let (bytes, _) = render(&figure.chart, format).map_err(|message| ReportError::Draw {
            path: path.clone(),
            message,
        })?;
        staged.push(Staged::bytes(&path, &bytes, true)?);
        entries.push(FigureEntry {
            file,
            title: figure.chart.title.clone(),
            shows: figure.shows.clone(),
        });
    }
    let scenario = contents.metadata.get("drumdrive.scenario").cloned().unwrap_or_default();
    let provenance: BTreeMap<String, String> = contents
        .metadata
        .into_iter()
        .filter(|(k, _)| k.starts_with("drumdrive.") && k != "drumdrive.scenario")
        .collect();
    let page = html::Page {
        title: format!("drumdrive report: {} ({})", dir.display(), contents.kind),
        provenance: &provenance,
        scenario: &scenario,
        tables: contents.tables,
        figures: &entries,
    };
    staged.push(Staged::bytes(
        &dir.join("report.html"),
        html::page(&page).as_bytes(),
        true,
    )?);
    let json = manifest::manifest_json(contents.kind, format.extension(), &entries);
    staged.push(Staged::bytes(&dir.join("report.json"), json.as_bytes(), true)?);
    let stale = stale_figures(&figures_dir, &staged)?;
    commit(staged, &stale)?;
    Ok(entries)
}

/// The files in `figures_dir` (not dot-files) that none of `staged` becomes.
fn stale_figures(figures_dir: &Path, staged: &[Staged]) -> Result<Vec<PathBuf>, ReportError> {
    let io = |source| ReportError::Io {
        action: "list",
        path: figures_dir.to_owned(),
        source,
    };
    let mut found = Vec::new();
    for entry in std::fs::read_dir(figures_dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let hidden = path.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'));
        if path.is_file() && !hidden {
            found.push(path);
        }
    }
    Ok(crate::output::files::unstaged(found, staged))
}

/// The scenario in the `drumdrive.scenario` metadata of the file read as `table` from `path`.
fn scenario_of(path: &Path, table: &ReadTable) -> Result<Scenario, ReportError> {
    let text = table
        .metadata()
        .get("drumdrive.scenario")
        .ok_or_else(|| ReportError::MissingMetadata {
            path: path.to_owned(),
            key: "drumdrive.scenario",
        })?;
    let origin = format!("{} (drumdrive.scenario)", path.display());
    Scenario::from_toml_str(text, &origin).map_err(|source| ReportError::Scenario {
        path: path.to_owned(),
        source: Box::new(source),
    })
}

/// The name of output directory `dir` in legends: its last component.
fn dir_label(dir: &Path) -> String {
    dir.file_name()
        .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The unit of a statistic or column from its name's suffix, for axis labels.
fn unit(name: &str) -> &'static str {
    [
        ("_rad_s", "rad/s"),
        ("_nm", "N·m"),
        ("_n", "N"),
        ("_a", "A"),
        ("_s", "s"),
    ]
    .iter()
    .find(|(suffix, _)| name.ends_with(suffix))
    .map_or("1", |(_, unit)| unit)
}
