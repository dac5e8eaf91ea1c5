//! Validation of the `[study]` section ([`super::study`]): its values on their own in stage 1,
//! its relations with the design and the step grid in stage 2. Each issue names the field
//! (`study.tolerances."motor.u"`, `study.inclusions.width`, …), its value and what is allowed.

use super::issues::{physical, real, toml_repr, Issues};
use super::relations::grid_steps;
use super::study::{
    DistSpec, SamplingDesign, StudyErrors, StudyInclusions, StudySection, StudyStop, StudySubset, Threshold,
    ISO_GRADES, THRESHOLD_FLAGS,
};
use super::RunSection;
use crate::model::design::{real_parameter_paths, real_parameter_unit, Design, INTEGER_PARAMETER_PATHS};
use crate::model::mesh::MAX_PAIRS;
use crate::sampling::Distribution;
use crate::stats::window::NUMERIC_STATISTICS;
use std::f64::consts::FRAC_PI_2;

/// Most instances a study may have: 1e8 resolve a probability to 1e-8, beyond any
/// reliability target of a cutting unit, and the inclusion pre-pass and the summaries (which
/// read each statistic's column whole, 0.8 GB at 1e8) stay proportionate to the study.
pub const MAX_INSTANCES: u64 = 100_000_000;

/// Largest mean inclusion count per instance, `λ·(t_to − t_from)`: the Poisson pmf of
/// `sampling::poisson` is accurate up to a mean of about 1000, and the pre-pass draws every
/// instance's count (about λ·T terms each) before anything is integrated.
pub const MAX_INCLUSION_MEAN: f64 = 1000.0;

/// Most inclusions one instance may carry (`study.inclusions.cap`): each is a load pulse
/// the integrator visits; the default cap at [`MAX_INCLUSION_MEAN`] is 1230.
pub const MAX_INCLUSIONS: u64 = 10_000;

/// Stage 1: counts, times, bounds, thresholds, the error grade and the inclusion rate.
pub(super) fn values(out: &mut Issues, s: &StudySection) {
    let subset = s.design == SamplingDesign::Subset;
    if !subset && !(1..=MAX_INSTANCES).contains(&s.instances) {
        out.push(
            "study.instances",
            s.instances,
            format!("must be in 1..={MAX_INSTANCES} (MAX_INSTANCES)"),
        );
    }
    if s.design == SamplingDesign::Saltelli {
        saltelli(out, s);
    }
    if let Some(stop) = &s.stop {
        stop_rules(out, s, stop);
    }
    match (&s.subset, subset) {
        (Some(sub), true) => subset_rules(out, s, sub),
        (None, true) => out.push(
            "study.design",
            "\"subset\"",
            "needs a [study.subset] section naming the event (statistic, op, value)",
        ),
        (Some(_), false) => out.push(
            "study.subset",
            "(given)",
            format!(
                "is read with design = \"subset\" only; design is {}",
                toml_repr(&s.design)
            ),
        ),
        (None, false) => {}
    }
    if s.design_file.is_some() && s.design != SamplingDesign::Random {
        let rule = "must be \"random\" with a design file: the file places the instances, the \
                    other draws are random";
        out.push("study.design", toml_repr(&s.design), rule);
    }
    if s.design_file.is_some() && s.stop.is_some() {
        out.push(
            "study.stop",
            "(given)",
            "cannot be used with a design file: the file fixes the instances",
        );
    }
    out.non_negative("study.t_from", s.t_from);
    out.positive("study.t_to", s.t_to);
    if let Some(m) = s.max_compression_m {
        out.positive_in("study.max_compression_m", m, physical(1e-7, 1.0, "m"));
    }
    for (k, t) in s.threshold.iter().enumerate() {
        threshold(out, &format!("study.threshold[{k}]"), t);
    }
    if let Some(e) = &s.errors {
        errors_form(out, e);
    }
    if let Some(inc) = &s.inclusions {
        inclusion_counts(out, s, inc);
    }
}

/// Most levels of a subset simulation (`study.subset.max_levels`): p0^29 is below 1e-20 for
/// any allowed p0.
pub const MAX_SUBSET_LEVELS: u64 = 30;

/// Samples per level of a subset simulation: at least [`MIN_SAMPLES_PER_LEVEL`] (fewer make
/// the level quantiles meaningless), at most 1e6.
pub const MIN_SAMPLES_PER_LEVEL: u64 = 10;
pub const MAX_SAMPLES_PER_LEVEL: u64 = 1_000_000;

/// `[study.subset]`: a continuous statistic, a finite value, N·p0 chains that divide N, the
/// levels and runs in range, and nothing that contradicts it (`[study.stop]`, thresholds).
fn subset_rules(out: &mut Issues, s: &StudySection, sub: &StudySubset) {
    let name = sub.statistic.as_str();
    let continuous: Vec<&str> = NUMERIC_STATISTICS
        .iter()
        .filter(|n| !n.ends_with("_planet"))
        .copied()
        .collect();
    if !continuous.contains(&name) {
        let what = if THRESHOLD_FLAGS.contains(&name) {
            "is a flag"
        } else if NUMERIC_STATISTICS.contains(&name) {
            "is an index column (a planet number)"
        } else {
            "is not a statistic"
        };
        let rule = format!(
            "{what}: subset simulation needs a continuous statistic; allowed: one of {}",
            continuous.join(", ")
        );
        out.push("study.subset.statistic", format!("{name:?}"), rule);
    }
    if !sub.value.is_finite() {
        out.push("study.subset.value", sub.value, "must be finite");
    }
    let n = sub.samples_per_level();
    if !(MIN_SAMPLES_PER_LEVEL..=MAX_SAMPLES_PER_LEVEL).contains(&n) {
        out.push(
            "study.subset.samples_per_level",
            n,
            format!("must be in {MIN_SAMPLES_PER_LEVEL}..={MAX_SAMPLES_PER_LEVEL}"),
        );
    }
    let p0 = sub.p0();
    let chains = n as f64 * p0;
    if !(p0 > 0.0 && p0 <= 0.5) {
        out.push("study.subset.p0", p0, "must be in (0, 0.5]");
    } else if chains.fract() != 0.0 || chains < 1.0 || !n.is_multiple_of(chains as u64) {
        let rule = format!(
            "samples_per_level·p0 = {chains} must be a whole number of chains that divides \
             samples_per_level = {n} (each chain makes 1/p0 samples): e.g. p0 = 0.1, 0.2, 0.25 or 0.5"
        );
        out.push("study.subset.p0", p0, rule);
    }
    let levels = sub.max_levels();
    if !(1..=MAX_SUBSET_LEVELS).contains(&levels) {
        out.push(
            "study.subset.max_levels",
            levels,
            format!("must be in 1..={MAX_SUBSET_LEVELS} (MAX_SUBSET_LEVELS)"),
        );
    }
    let runs = sub.runs();
    if runs == 0 || runs.saturating_mul(n).saturating_mul(levels) > MAX_INSTANCES {
        let rule =
            format!("must be at least 1, with runs·samples_per_level·max_levels ≤ MAX_INSTANCES = {MAX_INSTANCES}");
        out.push("study.subset.runs", runs, rule);
    }
    if s.stop.is_some() {
        out.push(
            "study.stop",
            "(given)",
            "cannot be used with design = \"subset\": the levels decide the evaluations",
        );
    }
    if !s.threshold.is_empty() {
        out.push(
            "study.threshold",
            format!("({} given)", s.threshold.len()),
            "is not read with design = \"subset\": the event is [study.subset]'s; remove them",
        );
    }
}

/// `[study.stop]`: at least one rule, each a finite positive bound (the absolute half-width
/// below 1), `statistics` exactly with `mean_rel_half_width` and each a summarised
/// statistic, thresholds for the threshold rules, counts in range, and a design whose first
/// n instances are the study of n (`random`: under `lhs` and `saltelli` they are not).
fn stop_rules(out: &mut Issues, s: &StudySection, stop: &StudyStop) {
    let rules = [
        ("rel_half_width", stop.rel_half_width),
        ("abs_half_width", stop.abs_half_width),
        ("cov", stop.cov),
        ("mean_rel_half_width", stop.mean_rel_half_width),
    ];
    if rules.iter().all(|(_, v)| v.is_none()) {
        out.push(
            "study.stop",
            "(no rule)",
            "needs at least one of rel_half_width, abs_half_width, cov, mean_rel_half_width",
        );
    }
    for (name, value) in rules {
        if let Some(v) = value {
            let field = format!("study.stop.{name}");
            if name == "abs_half_width" {
                if !(v > 0.0 && v < 1.0) {
                    out.push(field, real(v), "must be in (0, 1): a probability's half-width");
                }
            } else {
                out.positive(&field, v);
            }
        }
    }
    if stop.mean_rel_half_width.is_some() && stop.statistics.is_empty() {
        out.push(
            "study.stop.statistics",
            "[]",
            "needs the statistics whose mean mean_rel_half_width bounds",
        );
    }
    if stop.mean_rel_half_width.is_none() && !stop.statistics.is_empty() {
        out.push(
            "study.stop.statistics",
            format!("{:?}", stop.statistics),
            "is only read with mean_rel_half_width",
        );
    }
    for (k, name) in stop.statistics.iter().enumerate() {
        let summarised = NUMERIC_STATISTICS.contains(&name.as_str()) && !name.ends_with("_planet");
        if !summarised {
            let rule = format!(
                "must be a numeric statistic of the summary; allowed: one of {}",
                NUMERIC_STATISTICS
                    .iter()
                    .filter(|n| !n.ends_with("_planet"))
                    .copied()
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            out.push(format!("study.stop.statistics[{k}]"), name, rule);
        }
    }
    if stop.has_threshold_rule() && s.threshold.is_empty() {
        out.push(
            "study.stop",
            "rel_half_width, abs_half_width or cov",
            "bound thresholds' intervals, and the study has no [[study.threshold]]",
        );
    }
    if !(1..=MAX_INSTANCES).contains(&stop.max_instances) {
        out.push(
            "study.stop.max_instances",
            stop.max_instances,
            format!("must be in 1..={MAX_INSTANCES} (MAX_INSTANCES)"),
        );
    }
    if stop.round == Some(0) {
        out.push("study.stop.round", 0, "must be at least 1");
    }
    if s.design != SamplingDesign::Random {
        let design = toml_repr(&s.design);
        let rule = "must be \"random\" with [study.stop]: a stopped study is the study of the \
                    count it reached only when instance i's inputs depend on (seed, i) alone";
        out.push("study.design", design, rule);
    }
}

/// A saltelli design has at least one factor, and its N·(k + 2) instances stay within
/// [`MAX_INSTANCES`].
fn saltelli(out: &mut Issues, s: &StudySection) {
    let k = s.tolerances.len() as u64 + u64::from(s.errors.is_some()) + u64::from(s.inclusions.is_some());
    if k == 0 {
        let rule = "needs at least one factor: a [study.tolerances] entry, [study.errors] or \
                    [study.inclusions]";
        out.push("study.design", "\"saltelli\"", rule.to_string());
    } else if s.instances.saturating_mul(k + 2) > MAX_INSTANCES {
        let rule = format!(
            "with design = \"saltelli\" and k = {k} factors the study runs instances·(k + 2) = {} \
             instances, above MAX_INSTANCES = {MAX_INSTANCES}; allowed: instances ≤ {}",
            s.instances.saturating_mul(k + 2),
            MAX_INSTANCES / (k + 2)
        );
        out.push("study.instances", s.instances, rule);
    }
}

/// A rate ≥ 0 whose mean count over the window is at most [`MAX_INCLUSION_MEAN`], and a
/// cap of at most [`MAX_INCLUSIONS`]: checked before the pre-pass draws any count.
fn inclusion_counts(out: &mut Issues, s: &StudySection, inc: &StudyInclusions) {
    out.non_negative("study.inclusions.rate", inc.rate);
    let window = s.t_to - s.t_from;
    let mean = inc.rate * window;
    if inc.rate.is_finite() && window.is_finite() && mean > MAX_INCLUSION_MEAN {
        let rule = format!(
            "the mean count per instance rate·(t_to − t_from) = {mean:e} is above \
             MAX_INCLUSION_MEAN = {MAX_INCLUSION_MEAN}; allowed: rate ≤ {:e} 1/s for this window",
            MAX_INCLUSION_MEAN / window
        );
        out.push("study.inclusions.rate", real(inc.rate), rule);
    }
    if let Some(cap) = inc.cap.filter(|&c| c > MAX_INCLUSIONS) {
        let rule = format!("must be at most MAX_INCLUSIONS = {MAX_INCLUSIONS}");
        out.push("study.inclusions.cap", cap, rule);
    }
}

/// Stage 2: the window on the step grid, the tolerances against the design, and every
/// distribution against the values its quantity may take.
pub(super) fn relations(out: &mut Issues, d: &Design, run: &RunSection, s: &StudySection) {
    window(out, run.dt, s);
    let mut nominal = d.clone();
    for (key, spec) in &s.tolerances {
        tolerance(out, &mut nominal, key, spec, s.errors.as_ref());
    }
    if let Some(e) = &s.errors {
        error_distributions(out, d, e);
    }
    if let Some(inc) = &s.inclusions {
        inclusions(out, inc);
    }
}

/// A known statistic and a finite value; a flag's value strictly between 0 and 1.
fn threshold(out: &mut Issues, at: &str, t: &Threshold) {
    let name = t.statistic.as_str();
    let flag = THRESHOLD_FLAGS.contains(&name);
    if !flag && !NUMERIC_STATISTICS.contains(&name) {
        let rule = format!(
            "is not a statistic; allowed: one of {} or the flags {}",
            NUMERIC_STATISTICS.join(", "),
            THRESHOLD_FLAGS.join(", ")
        );
        out.push(format!("{at}.statistic"), format!("{name:?}"), rule);
    }
    if !t.value.is_finite() {
        out.push(format!("{at}.value"), t.value, "must be finite");
    } else if flag && !(t.value > 0.0 && t.value < 1.0) {
        let rule = format!(
            "must be strictly between 0 and 1 for the flag {name} (false = 0, true = 1; \
             op = \">\" with value = 0.5 means \"is true\")"
        );
        out.push(format!("{at}.value"), t.value, rule);
    }
}

/// `[study.errors]`: a grade in [`ISO_GRADES`], or explicit distributions, not both, not neither.
fn errors_form(out: &mut Issues, e: &StudyErrors) {
    let explicit = e.f_pt.is_some() || e.f_fa.is_some() || e.phi.is_some();
    match e.grade {
        Some(g) if !ISO_GRADES.contains(&g) => out.push(
            "study.errors.grade",
            g,
            format!(
                "must be an ISO 1328-1:2013 flank tolerance class in {}..={}",
                ISO_GRADES.start(),
                ISO_GRADES.end()
            ),
        ),
        Some(g) if explicit => out.push(
            "study.errors.grade",
            g,
            "excludes explicit f_pt, f_fa and phi distributions: give a grade or distributions, not both",
        ),
        None if !explicit => out.push(
            "study.errors",
            "{}",
            "needs a grade or at least one of the distributions f_pt, f_fa, phi",
        ),
        _ => {}
    }
}

/// `t_from < t_to`, both whole numbers of steps within the step counter's range.
fn window(out: &mut Issues, dt: f64, s: &StudySection) {
    let from = grid_steps(out, "study.t_from", s.t_from, dt);
    let to = grid_steps(out, "study.t_to", s.t_to, dt);
    if let (Some(from), Some(to)) = (from, to) {
        if from >= to {
            let rule = format!(
                "must be above study.t_from = {} s (at least one step dt = {dt} s)",
                s.t_from
            );
            out.push("study.t_to", s.t_to, rule);
        }
    }
}

/// One `[study.tolerances]` entry: a set real parameter, not one `[study.errors]` draws per
/// tooth, whose distribution is valid and stays within the parameter's physical range.
fn tolerance(out: &mut Issues, nominal: &mut Design, key: &str, spec: &DistSpec, errors: Option<&StudyErrors>) {
    let field = format!("study.tolerances.{key:?}");
    let value = toml_repr(spec);
    let checked = nominal_value(nominal, key)
        .and_then(|v| not_drawn_per_tooth(key, errors).map(|()| v))
        .and_then(|v| checked_distribution(&field, spec, Some(v), parameter_domain(key)));
    if let Err(rule) = checked {
        out.push(field, value, rule);
    }
}

/// Whether real parameter `path` may be a column of an outside design (`--design FILE`): as
/// for a tolerance key, a set real parameter that `[study.errors]` does not draw per tooth.
pub fn design_column_rule(d: &Design, path: &str, errors: Option<&StudyErrors>) -> Result<(), String> {
    nominal_value(&mut d.clone(), path).and_then(|_| not_drawn_per_tooth(path, errors))
}

/// Whether `x` may be the value of real parameter `path` in an outside design: finite and in
/// its physical range (as for a tolerance's values).
pub fn design_value_rule(path: &str, x: f64) -> Result<(), String> {
    let domain = parameter_domain(path);
    let low_ok = x > domain.min || (x == domain.min && !domain.min_open);
    let high_ok = x < domain.max || (x == domain.max && !domain.max_open);
    if !x.is_finite() {
        Err("must be finite".into())
    } else if !(low_ok && high_ok) {
        Err(format!("is outside the physical range {} of {path}", domain.describe()))
    } else {
        Ok(())
    }
}

/// The scenario value of real parameter `key`, or why `key` cannot be toleranced.
fn nominal_value(nominal: &mut Design, key: &str) -> Result<f64, String> {
    if INTEGER_PARAMETER_PATHS.contains(&key) {
        return Err(format!(
            "{key} is an integer parameter; allowed: a real parameter ({})",
            real_parameter_paths().collect::<Vec<_>>().join(", ")
        ));
    }
    if real_parameter_unit(key).is_none() {
        return Err(format!(
            "{key} is not a real parameter of the design; allowed: one of {}",
            real_parameter_paths().collect::<Vec<_>>().join(", ")
        ));
    }
    nominal.real_parameter_mut(key).copied().ok_or_else(|| {
        format!("{key} is optional and not set in this scenario: set it to give the tolerance its nominal value")
    })
}

/// `errors.f_pt`, `errors.f_fa` and `errors.phi` are the default of every tooth: toleranced,
/// they would be overwritten when `[study.errors]` draws that field per tooth.
fn not_drawn_per_tooth(key: &str, errors: Option<&StudyErrors>) -> Result<(), String> {
    let Some(e) = errors else { return Ok(()) };
    let drawn = match key {
        "errors.f_pt" => e.f_pt.is_some(),
        "errors.f_fa" => e.f_fa.is_some(),
        "errors.phi" => e.phi.is_some(),
        _ => false,
    };
    if drawn || (e.grade.is_some() && key.starts_with("errors.")) {
        return Err(format!(
            "[study.errors] draws {} per tooth, so a tolerance on the scenario's default would \
             have no effect; allowed: tolerance it or draw it per tooth, not both",
            key.trim_start_matches("errors.")
        ));
    }
    Ok(())
}

/// The explicit `[study.errors]` distributions, defaulting to the `[errors]` values.
fn error_distributions(out: &mut Issues, d: &Design, e: &StudyErrors) {
    let fields = [
        ("f_pt", &e.f_pt, d.errors.f_pt, Domain::ANY),
        ("f_fa", &e.f_fa, d.errors.f_fa, Domain::NON_NEGATIVE),
        ("phi", &e.phi, d.errors.phi, Domain::ANY),
    ];
    for (name, spec, nominal, domain) in fields {
        if let Some(spec) = spec {
            let field = format!("study.errors.{name}");
            if let Err(rule) = checked_distribution(&field, spec, Some(nominal), domain) {
                out.push(field, toml_repr(spec), rule);
            }
        }
    }
}

/// `[study.inclusions]`: amplitudes keep the load positive (> −1), widths are > 0, rise
/// fractions lie in [0, 0.5]; none has a nominal.
fn inclusions(out: &mut Issues, inc: &StudyInclusions) {
    let fields = [
        (
            "amplitude",
            &inc.amplitude,
            Domain::closed(-1.0, f64::INFINITY).open_min(),
        ),
        ("width", &inc.width, Domain::POSITIVE),
        ("tau", &inc.tau, Domain::closed(0.0, 0.5)),
    ];
    for (name, spec, domain) in fields {
        let field = format!("study.inclusions.{name}");
        if let Err(rule) = checked_distribution(&field, spec, None, domain) {
            out.push(field, toml_repr(spec), rule);
        }
    }
}

/// `spec` as a distribution checked by [`Distribution::validate`] and against `domain`.
fn checked_distribution(
    field: &str,
    spec: &DistSpec,
    nominal: Option<f64>,
    domain: Domain,
) -> Result<Distribution, String> {
    let dist = spec.distribution(nominal)?;
    dist.validate(field, domain.min)
        .map_err(|m| without_prefix(m, &format!("{field}: ")))?;
    domain.contains(&dist)?;
    Ok(dist)
}

/// `message` without its leading `prefix` (the field, which the issue names already).
fn without_prefix(message: String, prefix: &str) -> String {
    message.strip_prefix(prefix).map(str::to_string).unwrap_or(message)
}

/// The values a quantity may take: `min` to `max`, each end open or closed.
#[derive(Debug, Clone, Copy)]
struct Domain {
    min: f64,
    min_open: bool,
    max: f64,
    max_open: bool,
}

impl Domain {
    const ANY: Domain = Domain::closed(f64::NEG_INFINITY, f64::INFINITY);
    const POSITIVE: Domain = Domain::closed(0.0, f64::INFINITY).open_min();
    const NON_NEGATIVE: Domain = Domain::closed(0.0, f64::INFINITY);

    /// `[min, max]`.
    const fn closed(min: f64, max: f64) -> Domain {
        Domain {
            min,
            min_open: false,
            max,
            max_open: false,
        }
    }

    /// The same without its lower end.
    const fn open_min(self) -> Domain {
        Domain { min_open: true, ..self }
    }

    /// The same without its upper end.
    const fn open_max(self) -> Domain {
        Domain { max_open: true, ..self }
    }

    /// The interval as text, e.g. `(0, 1.5707963267948966)` or `[0, inf)`.
    fn describe(&self) -> String {
        let open = if self.min_open || self.min.is_infinite() {
            '('
        } else {
            '['
        };
        let close = if self.max_open || self.max.is_infinite() {
            ')'
        } else {
            ']'
        };
        format!("{open}{}, {}{close}", self.min, self.max)
    }

    /// Whether `dist`'s support lies in the domain. A support bound counts as reachable
    /// (rounding can reach it) except the lognormal's 0.
    fn contains(&self, dist: &Distribution) -> Result<(), String> {
        let (lowest, highest) = dist.support();
        let lowest_reached = !matches!(dist, Distribution::LogNormal { .. });
        let low_ok = lowest > self.min || (lowest == self.min && !(self.min_open && lowest_reached));
        let high_ok = highest < self.max || (highest == self.max && !self.max_open);
        if low_ok && high_ok {
            return Ok(());
        }
        Err(format!(
            "{dist} takes values in [{lowest}, {highest}], outside the physical range {}; allowed: \
             a distribution whose values stay in {}",
            self.describe(),
            self.describe()
        ))
    }
}

/// The physical range of real parameter `path` (MODEL.md §1–§5, as stage 1 checks the
/// scenario's own values): dampings, ζm, β, the pick ripple and the form deviation ≥ 0; the
/// shape factor in [0, 1), tip relief in [0, 0.5], α in (0, π/2), contact ratios in
/// [1, MAX_PAIRS); the pitch deviation, its phase and γrs anything; the first pulse's start
/// and rise time ≥ 0, its amplitude > −1; every other real parameter
/// (inertias, stiffnesses, resistances, inductances, voltage, frequency, module, ratio, masses,
/// loads, Kloss values, backlash) > 0.
fn parameter_domain(path: &str) -> Domain {
    match path {
        "shafts.c_mpe" | "shafts.c_pd" | "planetary.c_ring" | "planetary.zeta_m" | "load.beta" | "load.a_pick"
        | "errors.f_fa" => Domain::NON_NEGATIVE,
        "planetary.shape_a" => Domain::closed(0.0, 1.0).open_max(),
        "planetary.tip_relief" => Domain::closed(0.0, 0.5),
        "planetary.alpha" => Domain::closed(0.0, FRAC_PI_2).open_min().open_max(),
        "planetary.eps_sp" | "planetary.eps_pr" => Domain::closed(1.0, MAX_PAIRS as f64).open_max(),
        "planetary.gamma_rs" | "errors.f_pt" | "errors.phi" => Domain::ANY,
        "load.pulse1.t" | "load.pulse1.tau" => Domain::NON_NEGATIVE,
        "load.pulse1.a" => Domain::closed(-1.0, f64::INFINITY).open_min(),
        _ => Domain::POSITIVE,
    }
}
