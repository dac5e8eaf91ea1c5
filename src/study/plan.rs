//! The plan of a Monte Carlo study: every instance's inputs, drawn on demand from the
//! scenario's `[study]` section ([`crate::scenario::study`]).
//!
//! # Reproducibility contract
//!
//! Every random number is a uniform `u = Stream::new(seed, path).uniform(i, 0)` of the
//! counter-based [`Stream`] keyed by the master `seed` and a parameter path, at counter
//! `i` = the instance index (draw 0), and every value is its inverse CDF `F⁻¹(u)`
//! ([`Distribution::quantile`]). The paths:
//!
//! - `tol/<path>`: the toleranced parameter `<path>` (a key of `[study.tolerances]`, e.g.
//!   `tol/motor.u`). Under `design = "random"`, `u` is the stream's uniform; under `"lhs"` it
//!   is [`latin_uniform`]`(stream, n, i)`: instance i lies in stratum π(i) of the n
//!   equal-probability strata of the (truncated) distribution, π keyed by the same stream.
//! - `teeth/sun/<t>/f_pt`, `teeth/sun/<t>/f_fa`, `teeth/sun/<t>/phi` (t = 0 … zs − 1), the
//!   same under `teeth/ring/<t>/…` (t < zr), and `teeth/planet<n>/<t>/f_pt`, `…/f_fa_sun`,
//!   `…/phi_sun`, `…/f_fa_ring`, `…/phi_ring` (n = 1 … N, t < zp): the tooth records, with
//!   `[study.errors]` only. A grade draws `f_pt = F⁻¹(u)` of N(0, fpT/(3√2)),
//!   `f_fα = |F⁻¹(u)|` of N(0, ffαT/6) and `φ = 2π·u` (tolerances from the nominal module and
//!   tooth counts); explicit distributions draw their fields by `F⁻¹(u)` and keep the
//!   scenario's records in the others. Metres and radians.
//! - `inclusions/count`: the number of inclusions, the Poisson(λ·T) count at `u`
//!   ([`poisson::count`], T = t_to − t_from).
//! - `inclusions/<k>/t`, `…/a`, `…/w`, `…/tau` (k = 0 … count − 1, in draw order): start
//!   `t = t_from + u·T` (in [t_from, t_to)), amplitude, width (s) and rise fraction `F⁻¹(u)`;
//!   the pulse's rise time is the fraction times the width, in s. The drawn inclusions are
//!   sorted by start time and appended to `load.pulse` after the scenario's own pulses.
//!
//! So under `random` instance i's inputs depend on (seed, i) alone: the first m instances of
//! a study of n are those of the same study with m instances. Under `lhs` the toleranced
//! values depend on n too; tooth errors and inclusions are drawn as under `random`.
//!
//! Under `saltelli` (issue 13 item 2) `instances` is the number of base samples N, and the
//! study has N·(k + 2) instances over its k factors ([`sobol_factors`]: the toleranced
//! scalars in key order, then the tooth errors as one factor, then the inclusions as one).
//! Instance `i = j·(k + 2) + m` is base sample j of matrix m: A (m = 0), B (m = 1) or
//! A_B^(f) (m = 2 + f, A with factor f from B). A draws factor values as `random` does for
//! instance j; B draws them from the same paths prefixed `sobolB/` (`sobolB/tol/motor.u`,
//! `sobolB/teeth/sun/0/f_pt`, `sobolB/inclusions/count`, …) at counter j. So the A rows of
//! a saltelli study are the first N instances of the `random` study.
//!
//! Every instance's uniforms form one latent vector of fixed length ([`StudyPlan::latent`],
//! [`StudyPlan::latent_dim`]; issue 14 item 1), which [`StudyPlan::inputs_from_latent`]
//! turns into inputs; [`StudyPlan::inputs`] is exactly that, so a sampler that moves latent
//! vectors (subset simulation) integrates the instances a study would.
//!
//! [`StudyPlan::new`] draws every instance's inclusion count first and refuses a study in
//! which one exceeds the cap (default [`poisson::cap`]`(λ·T)`, P(count > cap) ≤ 1e-12).

use crate::integration::InstanceInputs;
use crate::integration::Integration;
use crate::model::design::{real_parameter_unit, Design, PulseDesign};
use crate::model::teeth::{PlanetToothRecord, ToothRecord, ToothRecords};
use crate::sampling::lhs::latin_uniform;
use crate::sampling::{poisson, Distribution, Stream};
use crate::scenario::design_file::DesignTable;
use crate::scenario::study::{DistSpec, SamplingDesign, StudyErrors, StudyInclusions, StudySection};
use crate::scenario::{validate_instance, RunSection, Scenario};

use std::f64::consts::{PI, SQRT_2};

/// The draw of a stream that every value uses.
const DRAW: u32 = 0;

/// The path prefix of a saltelli study's B matrix draws.
const SOBOL_B: &str = "sobolB/";

/// Why a study's inputs cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The scenario has no `[study]` section.
    #[error("scenario {origin} has no [study] section: a study needs one (instances, seed, design, window)")]
    NoStudy { origin: String },
    /// An instance drew more inclusions than the cap allows.
    #[error(
        "instance {instance}: {count} inclusions drawn, above the cap {cap} (λ·T = {mean:?}); \
         raise study.inclusions.cap or lower the rate"
    )]
    InclusionCap {
        instance: u64,
        count: u64,
        cap: u64,
        mean: f64,
    },
    /// The study's resolved scenario names an outside design that was not given.
    #[error(
        "the study was placed by the design file {file} (FNV-1a {hash}): give it again with \
         --design {file}"
    )]
    DesignFileMissing { file: String, hash: String },
    /// An instance index beyond the study.
    #[error("instance {instance} is not in the study: it has {instances} instances, numbered from 0")]
    NoInstance { instance: u64, instances: u64 },
}

/// The column name of real parameter `path`: `in_<path, '.' → '_'>_<unit>`, e.g.
/// `in_motor_u_v`; `None` if `path` is not a real parameter.
pub fn scalar_column(path: &str) -> Option<String> {
    real_parameter_unit(path).map(|unit| format!("in_{}_{unit}", path.replace('.', "_")))
}

/// A study's plan: the nominal design and how each instance departs from it.
#[derive(Debug, Clone)]
pub struct StudyPlan {
    instances: u64,
    seed: u64,
    design_kind: SamplingDesign,
    nominal: Design,
    run: RunSection,
    integration: Integration,
    tolerances: Vec<Tolerance>,
    columns: Vec<String>,
    teeth: Option<ToothDraws>,
    inclusions: Option<InclusionDraws>,
    /// The B matrix's draws of a saltelli study.
    saltelli: Option<SaltelliB>,
    /// The outside design (`--design FILE`), whose values follow the drawn tolerances.
    outside: Option<DesignTable>,
}

/// Where a saltelli study's B matrix draws: the `sobolB/` streams of every factor.
#[derive(Debug, Clone)]
struct SaltelliB {
    base: u64,
    tolerances: Vec<Stream>,
    teeth: Option<ToothDraws>,
    inclusions: Option<InclusionDraws>,
}

/// The factors of a saltelli design of `study`, in matrix order: the toleranced scalars'
/// columns in key order, `tooth_errors` with `[study.errors]`, `inclusions` with
/// `[study.inclusions]`.
pub fn sobol_factors(study: &StudySection) -> Vec<String> {
    study
        .tolerances
        .keys()
        .map(|path| scalar_column(path).expect("validated: tolerance keys are real parameters"))
        .chain(study.errors.as_ref().map(|_| TOOTH_ERRORS.to_string()))
        .chain(study.inclusions.as_ref().map(|_| INCLUSIONS.to_string()))
        .collect()
}

/// The instances a study of `study` integrates: `instances`, or under saltelli
/// `instances·(k + 2)` for its k factors.
pub fn instance_count(study: &StudySection) -> u64 {
    match study.design {
        SamplingDesign::Saltelli => study.instances * (sobol_factors(study).len() as u64 + 2),
        _ => study.instances,
    }
}

/// The instances a study of `study` may draw: [`instance_count`], or with `[study.stop]` up
/// to its `max_instances`.
pub fn drawable_instances(study: &StudySection) -> u64 {
    study
        .stop
        .as_ref()
        .map_or_else(|| instance_count(study), |s| s.max_instances)
}

/// The names of the two grouped factors of a saltelli design.
pub const TOOTH_ERRORS: &str = "tooth_errors";
pub const INCLUSIONS: &str = "inclusions";

/// Where instance `i`'s factor values come from.
#[derive(Debug, Clone, Copy)]
struct Source {
    /// The counter of every draw: the instance, or a saltelli study's base sample.
    index: u64,
    /// Matrix m of a saltelli study (0: A, 1: B, 2 + f: A_B^(f)); `None` otherwise.
    matrix: Option<u64>,
}

impl Source {
    /// Whether factor `f` is drawn from the B matrix.
    fn takes_b(&self, f: usize) -> bool {
        self.matrix.is_some_and(|m| m == 1 || m == 2 + f as u64)
    }
}

impl PlanError {
    /// The error with the instance it happened at (an inclusion cap met in
    /// [`StudyPlan::inputs_from_latent`] is numbered 0 there).
    fn for_instance(self, i: u64) -> PlanError {
        match self {
            PlanError::InclusionCap { count, cap, mean, .. } => PlanError::InclusionCap {
                instance: i,
                count,
                cap,
                mean,
            },
            other => other,
        }
    }
}

impl StudyPlan {
    /// The plan of `scenario`'s `[study]`; draws every instance's inclusion count and fails
    /// on the first above the cap.
    pub fn new(scenario: &Scenario) -> Result<StudyPlan, PlanError> {
        let study = scenario.study().ok_or_else(|| PlanError::NoStudy {
            origin: scenario.origin().to_string(),
        })?;
        let nominal = scenario.design();
        let outside = match (&study.design_file, scenario.design_table()) {
            (Some(key), table) if table.is_none_or(|t| &t.key != key) => {
                return Err(PlanError::DesignFileMissing {
                    file: key.file.clone(),
                    hash: key.fnv1a64.clone(),
                })
            }
            (_, table) => table.cloned(),
        };
        // A tolerance on a path the outside design gives is superseded by it.
        let tolerances = study
            .tolerances
            .iter()
            .filter(|(path, _)| outside.as_ref().is_none_or(|t| t.column_of(path).is_none()))
            .map(|(path, spec)| Tolerance::new(study.seed, &nominal, path, spec))
            .collect::<Vec<_>>();
        let saltelli = (study.design == SamplingDesign::Saltelli).then(|| SaltelliB {
            base: study.instances,
            tolerances: study
                .tolerances
                .keys()
                .map(|path| Stream::new(study.seed, &format!("{SOBOL_B}tol/{path}")))
                .collect(),
            teeth: study
                .errors
                .as_ref()
                .map(|e| ToothDraws::new(study.seed, &nominal, e, SOBOL_B)),
            inclusions: study
                .inclusions
                .as_ref()
                .map(|inc| InclusionDraws::new(study, inc, SOBOL_B)),
        });
        let plan = StudyPlan {
            instances: drawable_instances(study),
            seed: study.seed,
            design_kind: study.design,
            columns: tolerances
                .iter()
                .map(|t| t.column.clone())
                .chain(outside.iter().flat_map(|t| {
                    t.key
                        .columns
                        .iter()
                        .map(|p| scalar_column(p).expect("checked: design columns are real parameters"))
                }))
                .collect(),
            outside,
            tolerances,
            teeth: study
                .errors
                .as_ref()
                .map(|e| ToothDraws::new(study.seed, &nominal, e, "")),
            inclusions: study.inclusions.as_ref().map(|inc| InclusionDraws::new(study, inc, "")),
            saltelli,
            integration: integration(scenario, study),
            run: scenario.run().clone(),
            nominal,
        };
        if let Some(inc) = &plan.inclusions {
            match &plan.saltelli {
                Some(b) => (0..b.base).try_for_each(|j| {
                    let draws = b.inclusions.as_ref().expect("drawn with the A matrix's");
                    inc.count(j).and(draws.count(j)).map(drop)
                })?,
                None => (0..plan.instances).try_for_each(|i| inc.count(i).map(drop))?,
            }
        }
        Ok(plan)
    }

    /// Instances per base sample of a saltelli study (k + 2); `None` for other designs.
    pub fn saltelli_width(&self) -> Option<u64> {
        self.saltelli.as_ref().map(|b| self.instances / b.base)
    }

    /// Where instance `i`'s draws come from.
    fn source(&self, i: u64) -> Source {
        match self.saltelli_width() {
            Some(w) => Source {
                index: i / w,
                matrix: Some(i % w),
            },
            None => Source { index: i, matrix: None },
        }
    }

    /// Number of instances.
    pub fn instances(&self) -> u64 {
        self.instances
    }

    /// Master seed of every stream.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Random or Latin hypercube placement of the toleranced parameters.
    pub fn design_kind(&self) -> SamplingDesign {
        self.design_kind
    }

    /// How every instance is integrated: the scenario's step and start, the study's window
    /// `[t_from, t_to]` on the step grid (integration stops at `t_to`) and divergence bound.
    pub fn integration(&self) -> Integration {
        self.integration
    }

    /// Column names of the toleranced parameters (see [`scalar_column`]), in key order.
    pub fn scalar_columns(&self) -> &[String] {
        &self.columns
    }

    /// The toleranced parameters' paths and distributions, in the order of
    /// [`StudyPlan::scalar_columns`].
    pub fn tolerances(&self) -> impl Iterator<Item = (&str, Distribution)> {
        self.tolerances.iter().map(|t| (t.path.as_str(), t.distribution))
    }

    /// The inputs of instance `i` (0 ≤ i < [`StudyPlan::instances`]): its latent uniforms
    /// ([`StudyPlan::latent`]) through [`StudyPlan::inputs_from_latent`], and an outside
    /// design's row i.
    pub fn inputs(&self, i: u64) -> Result<InstanceInputs, PlanError> {
        if i >= self.instances {
            return Err(PlanError::NoInstance {
                instance: i,
                instances: self.instances,
            });
        }
        let row = self.outside.as_ref().map(|t| t.rows[i as usize].as_slice());
        let mut inputs = self.build(&self.latent(i), row).map_err(|e| e.for_instance(i))?;
        inputs.instance = i;
        Ok(inputs)
    }

    /// The length d of every instance's latent vector (issue 14 item 1): one uniform per
    /// toleranced scalar; per tooth record field of every gear (sun, ring, then planets 1 … N)
    /// with `[study.errors]`; with `[study.inclusions]` the count and four per slot (start,
    /// amplitude, width, rise) for as many slots as the cap.
    pub fn latent_dim(&self) -> usize {
        self.tolerances.len()
            + self.teeth.as_ref().map_or(0, ToothDraws::len)
            + self.inclusions.as_ref().map_or(0, |inc| 1 + 4 * inc.cap as usize)
    }

    /// Where the inclusion count's uniform sits in a latent vector (after the scalars and
    /// tooth fields, before the slots); `None` without `[study.inclusions]`. A sampler that
    /// moves latent vectors rejects a count above the cap there.
    pub fn latent_count_index(&self) -> Option<usize> {
        self.inclusions
            .as_ref()
            .map(|_| self.tolerances.len() + self.teeth.as_ref().map_or(0, ToothDraws::len))
    }

    /// Whether latent `u` lies in the study's support: its inclusion count (when there are
    /// inclusions) is at most the cap. [`StudyPlan::inputs_from_latent`] refuses the others.
    pub fn latent_admissible(&self, u: &[f64]) -> bool {
        match (&self.inclusions, self.latent_count_index()) {
            (Some(inc), Some(k)) => poisson::count(inc.mean, u[k]) <= inc.cap,
            _ => true,
        }
    }

    /// Instance `i`'s own latent uniforms, in the order of [`StudyPlan::latent_dim`]: the
    /// uniforms its inputs are drawn from (of its matrix's streams under saltelli, its
    /// stratum's under lhs). A tooth field the errors keep and the slots past the drawn
    /// inclusion count hold their streams' uniforms too, unused.
    pub fn latent(&self, i: u64) -> Vec<f64> {
        let src = self.source(i);
        let b = self.saltelli.as_ref();
        let mut u: Vec<f64> = self
            .tolerances
            .iter()
            .enumerate()
            .map(|(f, t)| match b.filter(|_| src.takes_b(f)) {
                Some(b) => b.tolerances[f].uniform(src.index, DRAW),
                None => self.uniform(t, src.index),
            })
            .collect();
        // The grouped factors follow the tolerances in the factor order of `sobol_factors`.
        let teeth_factor = self.tolerances.len();
        let inclusion_factor = teeth_factor + usize::from(self.teeth.is_some());
        let teeth = match b.filter(|_| src.takes_b(teeth_factor)) {
            Some(b) => b.teeth.as_ref(),
            None => self.teeth.as_ref(),
        };
        if let Some(teeth) = teeth {
            teeth.uniforms(src.index, &mut u);
        }
        let draws = match b.filter(|_| src.takes_b(inclusion_factor)) {
            Some(b) => b.inclusions.as_ref(),
            None => self.inclusions.as_ref(),
        };
        if let Some(inc) = draws {
            inc.uniforms(src.index, &mut u);
        }
        u
    }

    /// The inputs at latent uniforms `u` (length [`StudyPlan::latent_dim`]), numbered 0:
    /// bit for bit those of instance i when `u` is [`StudyPlan::latent`]`(i)` (without an
    /// outside design's row, which is not latent). An inclusion count above the cap is an
    /// error (a subset-simulation proposal there is rejected).
    pub fn inputs_from_latent(&self, u: &[f64]) -> Result<InstanceInputs, PlanError> {
        self.build(u, None)
    }

    /// The inputs at latent `u` with an outside design's `row`.
    fn build(&self, u: &[f64], row: Option<&[f64]>) -> Result<InstanceInputs, PlanError> {
        assert_eq!(u.len(), self.latent_dim(), "a latent vector of the plan's dimension");
        let mut design = self.nominal.clone();
        let (scalar_u, rest) = u.split_at(self.tolerances.len());
        let mut scalars: Vec<f64> = self
            .tolerances
            .iter()
            .zip(scalar_u)
            .map(|(t, &u)| t.apply(&mut design, u))
            .collect();
        if let (Some(t), Some(row)) = (&self.outside, row) {
            for (path, &value) in t.key.columns.iter().zip(row) {
                *design
                    .real_parameter_mut(path)
                    .expect("checked: design columns are set real parameters") = value;
                scalars.push(value);
            }
        }
        let mut records = ToothRecords::from_design(&design);
        let rest = match &self.teeth {
            Some(teeth) => {
                let (tooth_u, rest) = rest.split_at(teeth.len());
                teeth.apply(&mut records, tooth_u);
                rest
            }
            None => rest,
        };
        let inclusions = match &self.inclusions {
            Some(inc) => inc.draw(rest)?,
            None => Vec::new(),
        };
        design.load.pulse.extend(inclusions.iter().cloned());
        Ok(InstanceInputs {
            instance: 0,
            design,
            records,
            scalars,
            inclusions,
        })
    }

    /// Why the drawn design of `inputs` cannot be integrated: the rules it breaks
    /// ([`validate_instance`]: physical ranges, contact ratios, the RK4 step limit, …) as
    /// `field = value: rule`, joined by `; `; `None` for a valid design (issue 10 item 4).
    pub fn invalid_reason(&self, inputs: &InstanceInputs) -> Option<String> {
        let issues = validate_instance(&inputs.design, &self.run).err()?;
        let rules: Vec<String> = issues.0.iter().map(|i| i.to_string()).collect();
        Some(rules.join("; "))
    }

    /// The uniform behind toleranced parameter `t` of instance `i` (of base sample `i` of the
    /// A matrix, for saltelli).
    fn uniform(&self, t: &Tolerance, i: u64) -> f64 {
        match self.design_kind {
            SamplingDesign::Random | SamplingDesign::Saltelli | SamplingDesign::Subset => t.stream.uniform(i, DRAW),
            SamplingDesign::Lhs => latin_uniform(&t.stream, self.instances, i),
        }
    }
}

/// The integration settings of `study` in `scenario`.
fn integration(scenario: &Scenario, study: &StudySection) -> Integration {
    let dt = scenario.run().dt;
    Integration {
        dt,
        start: scenario.run().start,
        window: study.window(dt),
        max_compression: study
            .max_compression_m
            .expect("the bound is resolved when the scenario is read"),
        fatigue: scenario
            .fatigue()
            .map(|f| f.config().expect("validated with the scenario")),
    }
}

/// One toleranced parameter.
#[derive(Debug, Clone)]
struct Tolerance {
    path: String,
    column: String,
    distribution: Distribution,
    stream: Stream,
}

impl Tolerance {
    fn new(seed: u64, nominal: &Design, path: &str, spec: &DistSpec) -> Tolerance {
        let value = nominal.clone().real_parameter_mut(path).copied();
        Tolerance {
            path: path.to_string(),
            column: scalar_column(path).expect("validated: tolerance keys are real parameters"),
            distribution: spec
                .distribution(value)
                .expect("validated: the tolerance is a distribution"),
            stream: Stream::new(seed, &format!("tol/{path}")),
        }
    }

    /// Sets the parameter in `design` to the value at uniform `u` and returns it.
    fn apply(&self, design: &mut Design, u: f64) -> f64 {
        let x = self.distribution.quantile(u);
        *design
            .real_parameter_mut(&self.path)
            .expect("validated: tolerance keys are set real parameters") = x;
        x
    }
}

/// How `[study.errors]` draws one field of a tooth record from a uniform.
#[derive(Debug, Clone, Copy)]
enum FieldRule {
    /// The scenario's value stays.
    Keep,
    /// `F⁻¹(u)`.
    Quantile(Distribution),
    /// `|F⁻¹(u)|`.
    Magnitude(Distribution),
}

impl FieldRule {
    /// Sets `slot` from the field's uniform `u`.
    fn apply(&self, slot: &mut f64, u: f64) {
        match self {
            FieldRule::Keep => {}
            FieldRule::Quantile(d) => *slot = d.quantile(u),
            FieldRule::Magnitude(d) => *slot = d.quantile(u).abs(),
        }
    }
}

/// The rules of one gear's record fields: pitch deviation, form deviation, phase.
#[derive(Debug, Clone, Copy)]
struct ErrorRules {
    pitch: FieldRule,
    form: FieldRule,
    phase: FieldRule,
}

impl ErrorRules {
    /// The rules for a gear of `z` teeth and module `module` (m).
    fn new(e: &StudyErrors, nominal: &Design, module: f64, z: u32) -> ErrorRules {
        match e.grade {
            Some(grade) => ErrorRules {
                pitch: FieldRule::Quantile(centred_normal(iso_pitch_tolerance(grade, module, z) / (3.0 * SQRT_2))),
                form: FieldRule::Magnitude(centred_normal(iso_form_tolerance(grade, module) / 6.0)),
                phase: FieldRule::Quantile(Distribution::Uniform {
                    min: 0.0,
                    max: 2.0 * PI,
                }),
            },
            None => ErrorRules {
                pitch: explicit_rule(e.f_pt.as_ref(), nominal.errors.f_pt),
                form: explicit_rule(e.f_fa.as_ref(), nominal.errors.f_fa),
                phase: explicit_rule(e.phi.as_ref(), nominal.errors.phi),
            },
        }
    }
}

/// An explicit `[study.errors]` field: its distribution (default mean, median or mode: the
/// scenario's `nominal`), or the scenario's value where it is not given.
fn explicit_rule(spec: Option<&DistSpec>, nominal: f64) -> FieldRule {
    match spec {
        Some(spec) => FieldRule::Quantile(
            spec.distribution(Some(nominal))
                .expect("validated: [study.errors] distributions"),
        ),
        None => FieldRule::Keep,
    }
}

/// N(0, sd²).
fn centred_normal(sd: f64) -> Distribution {
    Distribution::Normal {
        mean: 0.0,
        sd,
        min: None,
        max: None,
    }
}

/// `√2^(A−5)`, the ISO 1328-1 class step factor.
fn iso_class_factor(grade: u32) -> f64 {
    libm::pow(2.0, (f64::from(grade) - 5.0) / 2.0)
}

/// ISO 1328-1:2013 single pitch tolerance `fpT = (0.001·d + 0.4·m + 5)·√2^(A−5)` µm (d = m·z,
/// m in mm; unrounded), in m, for module `module` (m) and `z` teeth.
fn iso_pitch_tolerance(grade: u32, module: f64, z: u32) -> f64 {
    let m = module * 1e3;
    let d = m * f64::from(z);
    (0.001 * d + 0.4 * m + 5.0) * iso_class_factor(grade) * 1e-6
}

/// ISO 1328-1:2013 profile form tolerance `ffαT = (0.55·m + 5)·√2^(A−5)` µm (m in mm;
/// unrounded), in m, for module `module` (m).
fn iso_form_tolerance(grade: u32, module: f64) -> f64 {
    (0.55 * module * 1e3 + 5.0) * iso_class_factor(grade) * 1e-6
}

/// One gear's rules and the streams of its teeth, `F` fields per tooth.
#[derive(Debug, Clone)]
struct GearDraws<const F: usize> {
    rules: [FieldRule; F],
    /// `streams[t][f]`: field f of tooth t.
    streams: Vec<[Stream; F]>,
}

impl<const F: usize> GearDraws<F> {
    /// The streams `<prefix>teeth/<gear>/<t>/<field>` of `z` teeth.
    fn new(seed: u64, prefix: &str, gear: &str, fields: [&str; F], rules: [FieldRule; F], z: u32) -> Self {
        let streams = (0..z)
            .map(|t| fields.map(|field| Stream::new(seed, &format!("{prefix}teeth/{gear}/{t}/{field}"))))
            .collect();
        GearDraws { rules, streams }
    }

    /// Uniforms per gear: `F` per tooth.
    fn len(&self) -> usize {
        F * self.streams.len()
    }

    /// Instance `i`'s uniforms, tooth by tooth, field by field, appended to `out`.
    fn uniforms(&self, i: u64, out: &mut Vec<f64>) {
        for streams in &self.streams {
            out.extend(streams.iter().map(|s| s.uniform(i, DRAW)));
        }
    }

    /// Sets the fields of `records` (listed by `slots` in rule order) from their uniforms `u`
    /// ([`GearDraws::uniforms`]'s order).
    fn apply<R>(&self, records: &mut [R], u: &[f64], slots: impl Fn(&mut R) -> [&mut f64; F]) {
        for (record, tooth_u) in records.iter_mut().zip(u.chunks(F)) {
            for ((slot, rule), &u) in slots(record).into_iter().zip(&self.rules).zip(tooth_u) {
                rule.apply(slot, u);
            }
        }
    }
}

/// The draws of every tooth record under `[study.errors]`.
#[derive(Debug, Clone)]
struct ToothDraws {
    sun: GearDraws<3>,
    ring: GearDraws<3>,
    /// Planets 1 … N.
    planets: Vec<GearDraws<5>>,
}

/// The stream path fields of a sun or ring tooth.
const GEAR_FIELDS: [&str; 3] = ["f_pt", "f_fa", "phi"];
/// The stream path fields of a planet tooth.
const PLANET_FIELDS: [&str; 5] = ["f_pt", "f_fa_sun", "phi_sun", "f_fa_ring", "phi_ring"];

impl ToothDraws {
    /// The draws of `[study.errors]` from the streams under `prefix` (empty, or `sobolB/`).
    fn new(seed: u64, nominal: &Design, e: &StudyErrors, prefix: &str) -> ToothDraws {
        let g = &nominal.planetary;
        let rules = |z| ErrorRules::new(e, nominal, g.module, z);
        let gear = |name: &str, z: u32| {
            let r = rules(z);
            GearDraws::new(seed, prefix, name, GEAR_FIELDS, [r.pitch, r.form, r.phase], z)
        };
        let p = rules(g.zp);
        let planet_rules = [p.pitch, p.form, p.phase, p.form, p.phase];
        ToothDraws {
            sun: gear("sun", g.zs),
            ring: gear("ring", g.zr),
            planets: (1..=g.n)
                .map(|n| GearDraws::new(seed, prefix, &format!("planet{n}"), PLANET_FIELDS, planet_rules, g.zp))
                .collect(),
        }
    }

    /// Uniforms of every tooth record: sun, ring, then planets 1 … N.
    fn len(&self) -> usize {
        self.sun.len() + self.ring.len() + self.planets.iter().map(GearDraws::len).sum::<usize>()
    }

    /// Instance `i`'s tooth uniforms, appended to `out` in [`ToothDraws::len`]'s order.
    fn uniforms(&self, i: u64, out: &mut Vec<f64>) {
        self.sun.uniforms(i, out);
        self.ring.uniforms(i, out);
        for p in &self.planets {
            p.uniforms(i, out);
        }
    }

    /// Sets the tooth records over the scenario's from their uniforms `u`.
    fn apply(&self, records: &mut ToothRecords, u: &[f64]) {
        let (sun, rest) = u.split_at(self.sun.len());
        let (ring, mut rest) = rest.split_at(self.ring.len());
        self.sun.apply(&mut records.sun, sun, gear_slots);
        self.ring.apply(&mut records.ring, ring, gear_slots);
        for (draws, teeth) in self.planets.iter().zip(&mut records.planets) {
            let (mine, others) = rest.split_at(draws.len());
            draws.apply(teeth, mine, planet_slots);
            rest = others;
        }
    }
}

/// A sun or ring record's fields in the order of [`GEAR_FIELDS`].
fn gear_slots(r: &mut ToothRecord) -> [&mut f64; 3] {
    [&mut r.f_pt, &mut r.f_fa, &mut r.phi]
}

/// A planet record's fields in the order of [`PLANET_FIELDS`].
fn planet_slots(r: &mut PlanetToothRecord) -> [&mut f64; 5] {
    [
        &mut r.f_pt,
        &mut r.f_fa_sun,
        &mut r.phi_sun,
        &mut r.f_fa_ring,
        &mut r.phi_ring,
    ]
}

/// The seam's hard inclusions: a Poisson process over `[t_from, t_to)`.
#[derive(Debug, Clone)]
struct InclusionDraws {
    /// The streams `<prefix>inclusions/<k>/<field>` of slots k < cap, fields
    /// [`INCLUSION_FIELDS`].
    slots: Vec<[Stream; 4]>,
    t_from: f64,
    t_to: f64,
    /// λ·T, the mean count.
    mean: f64,
    cap: u64,
    count: Stream,
    amplitude: Distribution,
    width: Distribution,
    /// Rise time as a fraction of the width.
    tau: Distribution,
}

impl InclusionDraws {
    fn new(study: &StudySection, inc: &StudyInclusions, prefix: &str) -> InclusionDraws {
        let mean = inc.rate * (study.t_to - study.t_from);
        let dist = |spec: &DistSpec| {
            spec.distribution(None)
                .expect("validated: [study.inclusions] distributions")
        };
        let cap = inc.cap.unwrap_or_else(|| poisson::cap(mean));
        InclusionDraws {
            slots: (0..cap)
                .map(|k| INCLUSION_FIELDS.map(|f| Stream::new(study.seed, &format!("{prefix}inclusions/{k}/{f}"))))
                .collect(),
            t_from: study.t_from,
            t_to: study.t_to,
            mean,
            cap,
            count: Stream::new(study.seed, &format!("{prefix}inclusions/count")),
            amplitude: dist(&inc.amplitude),
            width: dist(&inc.width),
            tau: dist(&inc.tau),
        }
    }

    /// Instance `i`'s inclusion count, an error above the cap.
    fn count(&self, i: u64) -> Result<u64, PlanError> {
        let count = poisson::count(self.mean, self.count.uniform(i, DRAW));
        if count > self.cap {
            return Err(PlanError::InclusionCap {
                instance: i,
                count,
                cap: self.cap,
                mean: self.mean,
            });
        }
        Ok(count)
    }

    /// Instance `i`'s uniforms: the count's, then every slot's fields, appended to `out`.
    fn uniforms(&self, i: u64, out: &mut Vec<f64>) {
        out.push(self.count.uniform(i, DRAW));
        for slot in &self.slots {
            out.extend(slot.iter().map(|s| s.uniform(i, DRAW)));
        }
    }

    /// The inclusions at uniforms `u` ([`InclusionDraws::uniforms`]'s order), sorted by
    /// start time; a count above the cap is an error (numbered instance 0).
    fn draw(&self, u: &[f64]) -> Result<Vec<PulseDesign>, PlanError> {
        let count = poisson::count(self.mean, u[0]);
        if count > self.cap {
            return Err(PlanError::InclusionCap {
                instance: 0,
                count,
                cap: self.cap,
                mean: self.mean,
            });
        }
        let mut pulses: Vec<PulseDesign> = u[1..]
            .chunks(4)
            .take(count as usize)
            .map(|s| self.inclusion(s))
            .collect();
        pulses.sort_by(|a, b| a.t.total_cmp(&b.t));
        Ok(pulses)
    }

    /// The inclusion of a slot's uniforms (start, amplitude, width, rise).
    fn inclusion(&self, u: &[f64]) -> PulseDesign {
        let start = self.t_from + u[0] * (self.t_to - self.t_from);
        let w = self.width.quantile(u[2]);
        PulseDesign {
            t: start.min(largest_below(self.t_to)),
            w,
            a: self.amplitude.quantile(u[1]),
            tau: self.tau.quantile(u[3]) * w,
        }
    }
}

/// The stream path fields of an inclusion slot, in latent order.
const INCLUSION_FIELDS: [&str; 4] = ["t", "a", "w", "tau"];

/// The largest f64 below `x` (> 0): keeps a start time that rounds up to `t_to` inside
/// `[t_from, t_to)`.
fn largest_below(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}
