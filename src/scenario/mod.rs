//! Scenario files: one drive design plus how to integrate it, read from TOML and validated
//! before anything is integrated.
//!
//! A scenario file has the six physical sections of [`Design`] (`[motor]`, `[shafts]`,
//! `[drum]`, `[planetary]`, `[errors]`, `[load]`, documented field by field in
//! [`crate::model::design`]) and a `[run]` section ([`RunSection`]). Unknown sections and
//! fields are errors. Optional sections are `#[serde(default)]` fields of the private file
//! struct: the `[study]` of a Monte Carlo study ([`study::StudySection`], [`Scenario::study`]).
//!
//! [`Scenario::from_path`] and [`Scenario::from_toml_str`] parse and then validate
//! ([`validate`]): a [`Scenario`] that exists has passed every rule, so [`Scenario::params`]
//! and the integrators may rely on it. [`Scenario::with_instances`] overrides a study's
//! instance count (re-validated), and [`Scenario::resolved_text`] writes the scenario after
//! overrides back as TOML that reads back to the same scenario. The shipped scenarios are in
//! `scenarios/`.

mod derived;
pub mod design_file;
pub mod excerpt;
pub mod fatigue;
mod issues;
mod relations;
pub mod study;
mod study_rules;
mod values;

use design_file::DesignTable;
pub use issues::{Issue, Issues};
pub use relations::{recorded_rows, GRID_TOLERANCE_STEPS, MAX_RECORDED_ROWS, MAX_STEPS};
pub use study_rules::{design_column_rule, design_value_rule, MAX_INCLUSIONS, MAX_INCLUSION_MEAN, MAX_INSTANCES};
pub use values::{MAX_PICKS, MAX_POLE_PAIRS, MAX_TEETH};

use crate::integration::default_max_compression;
use crate::model::design::{Design, DrumDesign, ErrorsDesign, LoadDesign, MotorDesign, PlanetaryDesign, ShaftsDesign};
use crate::model::initial::Start;
use crate::model::params::Params;
use crate::model::teeth::ToothRecords;
use fatigue::FatigueSection;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use study::StudySection;

/// How to integrate the scenario (MODEL.md §6, §9): the `[run]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// End time of the integration, s. Finite and > 0, and a whole number of steps: within
    /// 1e-6 of a step of `n·dt` for an integer `1 ≤ n ≤` [`MAX_STEPS`] (that `n` is
    /// [`Scenario::steps`]).
    pub t_end: f64,
    /// Fixed RK4 step `dt`, s. Finite and > 0, and below the largest stable step of the
    /// linearised mechanics (MODEL.md §9; the baseline's is about 84 µs, the recommended
    /// step about 20.6 µs, MODEL.md §10).
    pub dt: f64,
    /// Initial state: `"synchronous"` (the paper's start, MODEL.md §6) or `"loaded"` (static
    /// equilibrium at the loaded steady slip, which needs the base load below the breakdown
    /// torque, MODEL.md §9).
    pub start: Start,
    /// Record the end-of-step state of every `record_every`-th step (row 0 is always the
    /// initial state, MODEL.md §9); ≥ 1, default 1, and large enough that a run records at
    /// most [`MAX_RECORDED_ROWS`] rows ([`recorded_rows`]).
    #[serde(default = "default_record_every")]
    pub record_every: u64,
    /// Divergence bound on every compression, m (the rule: [`crate::integration::diverges`]);
    /// default [`crate::integration::default_max_compression`], 50× the static compression,
    /// filled in when the scenario is read (so `Some` in every [`Scenario`]). Finite, in
    /// [1e-7, 1] m (a tenth of a micrometre to a metre).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_compression_m: Option<f64>,
}

fn default_record_every() -> u64 {
    1
}

/// A validated scenario with the text it was read from.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    design: Design,
    run: RunSection,
    study: Option<StudySection>,
    fatigue: Option<FatigueSection>,
    text: String,
    origin: String,
    /// The outside design attached by [`Scenario::with_design_table`] (its key is in the
    /// study section).
    design_table: Option<std::sync::Arc<DesignTable>>,
}

/// Why a scenario could not be read. Every message names the scenario's path (or the origin
/// name given to [`Scenario::from_toml_str`]).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    /// The text is not TOML, or does not match the scenario's sections and fields: the line
    /// and column, a short excerpt of the line and toml's message, which names an unknown or
    /// missing field ([`excerpt::describe`]).
    #[error("scenario {origin}: {excerpt}")]
    Parse { origin: String, excerpt: String },
    /// The scenario parsed but breaks validation rules.
    #[error("scenario {origin} is invalid:\n{issues}")]
    Invalid { origin: String, issues: Issues },
}

/// The file as parsed, before validation (and as [`Scenario::resolved_text`] writes it).
/// New optional sections go here.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    motor: MotorDesign,
    shafts: ShaftsDesign,
    drum: DrumDesign,
    planetary: PlanetaryDesign,
    errors: ErrorsDesign,
    load: LoadDesign,
    run: RunSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    study: Option<StudySection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fatigue: Option<FatigueSection>,
}

impl Scenario {
    /// Reads, parses and validates the scenario file at `path`.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates scenario `text`; `origin` names it in messages (a path, or
    /// e.g. `"<test>"`).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            excerpt: excerpt::describe(&e, text),
        })?;
        Scenario::from_file(file, text.to_string(), origin.to_string())
    }

    /// Validates `file`, read from `text` at `origin`.
    fn from_file(file: ScenarioFile, text: String, origin: String) -> Result<Scenario, ScenarioError> {
        let design = Design {
            motor: file.motor,
            shafts: file.shafts,
            drum: file.drum,
            planetary: file.planetary,
            errors: file.errors,
            load: file.load,
        };
        if let Err(issues) = validate(&design, &file.run, file.study.as_ref()) {
            return Err(ScenarioError::Invalid { origin, issues });
        }
        if let Some(f) = &file.fatigue {
            // Rainflow and spectra cover the study window, or steps 1 … n_end of a plain run.
            let t_from = file.study.as_ref().map_or(file.run.dt, |s| s.t_from);
            let issues = f.validate(file.run.start, t_from);
            if !issues.is_empty() {
                return Err(ScenarioError::Invalid { origin, issues });
            }
        }
        // The divergence bound's default depends on the design: resolved here, so that the
        // resolved text (and every file's provenance) states the bound used.
        let bound = default_max_compression(&Params::new(&design, &ToothRecords::from_design(&design), file.run.dt));
        let mut run = file.run;
        run.max_compression_m.get_or_insert(bound);
        let mut study = file.study;
        if let Some(s) = study.as_mut() {
            s.max_compression_m.get_or_insert(bound);
        }
        Ok(Scenario {
            design,
            run,
            study,
            fatigue: file.fatigue,
            text,
            origin,
            design_table: None,
        })
    }

    /// The same scenario with the outside design `table` attached: the study's instance
    /// count becomes the table's rows and its `design_file` the table's key (issue 13 item
    /// 3). An error without a `[study]`.
    pub fn with_design_table(&self, table: DesignTable) -> Result<Scenario, ScenarioError> {
        let mut file = self.file();
        let Some(study) = file.study.as_mut() else {
            let mut issues = Issues::default();
            issues.push(
                "study",
                "(none)",
                "--design needs a [study] section: the scenario has none",
            );
            return Err(ScenarioError::Invalid {
                origin: self.origin.clone(),
                issues,
            });
        };
        study.instances = table.rows.len() as u64;
        study.design_file = Some(table.key.clone());
        let mut scenario = Scenario::from_file(file, self.text.clone(), self.origin.clone())?;
        scenario.design_table = Some(std::sync::Arc::new(table));
        Ok(scenario)
    }

    /// The outside design attached by [`Scenario::with_design_table`].
    pub fn design_table(&self) -> Option<&DesignTable> {
        self.design_table.as_deref()
    }

    /// The scenario as a file struct again.
    fn file(&self) -> ScenarioFile {
        let d = self.design.clone();
        ScenarioFile {
            motor: d.motor,
            shafts: d.shafts,
            drum: d.drum,
            planetary: d.planetary,
            errors: d.errors,
            load: d.load,
            run: self.run.clone(),
            study: self.study.clone(),
            fatigue: self.fatigue.clone(),
        }
    }

    /// The same scenario with the study's instance count set to `instances` (the
    /// `--instances` override), validated again. [`Scenario::text`] stays the text read;
    /// [`Scenario::resolved_text`] shows the override. An error if the scenario has no
    /// `[study]` or `instances` is not allowed (below 1).
    pub fn with_instances(&self, instances: u64) -> Result<Scenario, ScenarioError> {
        let mut file = self.file();
        let Some(study) = file.study.as_mut() else {
            let mut issues = Issues::default();
            issues.push(
                "study.instances",
                format!("{instances} (--instances)"),
                "needs a [study] section: the scenario has none",
            );
            return Err(ScenarioError::Invalid {
                origin: self.origin.clone(),
                issues,
            });
        };
        study.instances = instances;
        Scenario::from_file(file, self.text.clone(), self.origin.clone())
    }

    /// The scenario after overrides as TOML (every section, defaults written out): read
    /// back with [`Scenario::from_toml_str`] it gives the same design, run and study
    /// sections. Studies store it with their results.
    pub fn resolved_text(&self) -> String {
        toml::to_string(&self.file()).expect("a validated scenario has only TOML-representable values")
    }

    /// The six physical sections.
    pub fn design(&self) -> Design {
        self.design.clone()
    }

    /// The `[run]` section.
    pub fn run(&self) -> &RunSection {
        &self.run
    }

    /// The `[study]` section, if the scenario has one.
    pub fn study(&self) -> Option<&StudySection> {
        self.study.as_ref()
    }

    /// The `[fatigue]` section, if any (validated: its configuration builds).
    pub fn fatigue(&self) -> Option<&FatigueSection> {
        self.fatigue.as_ref()
    }

    /// What is allowed but unwise, for stderr (issue 10 item 6): a `dt` above the
    /// recommended step (a tenth of the shortest undamped period, MODEL.md §10) but under
    /// the stability limit, which the validation enforces.
    pub fn warnings(&self) -> Vec<String> {
        derived::step_above_recommended(&self.design, &self.run)
            .map(|recommended| {
                format!(
                    "{}: run.dt = {} s is above the recommended step {recommended:.3e} s (a \
                     tenth of the shortest undamped period, MODEL.md §10): beyond it the \
                     peak forces may leave 0.3 % of their converged values",
                    self.origin, self.run.dt
                )
            })
            .into_iter()
            .collect()
    }

    /// The derived parameters in f64, with the scenario's tooth records and step.
    pub fn params(&self) -> Params<f64> {
        Params::new(&self.design, &ToothRecords::from_design(&self.design), self.run.dt)
    }

    /// Number of steps, `round(t_end/dt)` (validated to be a whole number in 1 ..= [`MAX_STEPS`]).
    pub fn steps(&self) -> u64 {
        (self.run.t_end / self.run.dt).round() as u64
    }

    /// The TOML text the scenario was read from, unchanged.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The path or origin name the scenario was read from.
    pub fn origin(&self) -> &str {
        &self.origin
    }
}

/// Checks the design of one drawn study instance before it is integrated (issue 10 item 4):
/// the same three stages as [`validate`] on `design` and `run`, without the study's own
/// rules and without the loaded steady state (whose absence is the fate `no_steady_state`).
/// The issues of the first failing stage are returned.
pub fn validate_instance(design: &Design, run: &RunSection) -> Result<(), Issues> {
    first_failing_stage([
        &|| values::check(design, run, None),
        &|| relations::check(design, run, None),
        &|| derived::check_instance(design, run),
    ])
}

/// Checks `design`, `run` and `study` against every rule, in three stages: each value on its
/// own, then the relations between values (gear geometry, contact ratios, tooth indices, the
/// time grid, the study's window and distributions against the design), then what needs the
/// derived parameters (a loaded steady state, the RK4 stability limit). A stage runs only when
/// the previous one found nothing; all issues of the failing stage are returned.
pub fn validate(design: &Design, run: &RunSection, study: Option<&StudySection>) -> Result<(), Issues> {
    first_failing_stage([
        &|| values::check(design, run, study),
        &|| relations::check(design, run, study),
        &|| derived::check(design, run),
    ])
}

/// Runs `stages` in order until one finds issues, and returns those.
fn first_failing_stage(stages: [&dyn Fn() -> Issues; 3]) -> Result<(), Issues> {
    for stage in stages {
        let issues = stage();
        if !issues.is_empty() {
            return Err(issues);
        }
    }
    Ok(())
}
