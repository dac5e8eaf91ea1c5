//! Validation issues: which field, its value, what is allowed.

use serde::Serialize;
use std::fmt;

/// One broken rule: `field = value: rule`, e.g.
/// `planetary.zr = 60: must equal zs + 2·zp = 68`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Dotted path of the field in the scenario file, e.g. `load.pulse[0].tau`.
    pub field: String,
    /// The value as the file gives it (or as derived from it, which `field` then says).
    pub value: String,
    /// What is allowed, or why the value cannot be used.
    pub rule: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.rule)
    }
}

/// The issues a validation stage found, in the order of the file's sections.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Issues(pub Vec<Issue>);

impl Issues {
    /// Whether no rule was broken.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Records that `field` (with `value`) breaks `rule`.
    pub(super) fn push(&mut self, field: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) {
        self.0.push(Issue {
            field: field.into(),
            value: value.to_string(),
            rule: rule.into(),
        });
    }

    /// `v` must be finite and > 0.
    pub(super) fn positive(&mut self, field: impl Into<String>, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(field, real(v), "must be finite and > 0");
        }
    }

    /// `v` must be finite and ≥ 0.
    pub(super) fn non_negative(&mut self, field: impl Into<String>, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.push(field, real(v), "must be finite and ≥ 0");
        }
    }

    /// `v` must be finite.
    pub(super) fn finite(&mut self, field: impl Into<String>, v: f64) {
        if !v.is_finite() {
            self.push(field, real(v), "must be finite");
        }
    }

    /// `v` must be finite and > 0, and within `range`.
    pub(super) fn positive_in(&mut self, field: impl Into<String>, v: f64, range: Physical) {
        if v.is_finite() && v > 0.0 {
            self.within(field, v, range);
        } else {
            self.positive(field, v);
        }
    }

    /// `v` must be finite and ≥ 0, and within `range`.
    pub(super) fn non_negative_in(&mut self, field: impl Into<String>, v: f64, range: Physical) {
        if v.is_finite() && v >= 0.0 {
            self.within(field, v, range);
        } else {
            self.non_negative(field, v);
        }
    }

    /// `v` must be finite, and within `range`.
    pub(super) fn finite_in(&mut self, field: impl Into<String>, v: f64, range: Physical) {
        if v.is_finite() {
            self.within(field, v, range);
        } else {
            self.finite(field, v);
        }
    }

    /// `v` must lie within `range`.
    pub(super) fn within(&mut self, field: impl Into<String>, v: f64, range: Physical) {
        if !(range.min..=range.max).contains(&v) {
            self.push(
                field,
                real(v),
                format!("must be in {range} (the physical range of a shearer drive)"),
            );
        }
    }

    /// Integer `v` must be at least `min`.
    pub(super) fn at_least(&mut self, field: impl Into<String>, v: u64, min: u64) {
        if v < min {
            self.push(field, v, format!("must be ≥ {min}"));
        }
    }

    /// Integer `v` must be at most `max`, the bound named `bound`.
    pub(super) fn at_most(&mut self, field: impl Into<String>, v: u64, max: u64, bound: &str) {
        if v > max {
            self.push(field, v, format!("must be at most {bound} = {max}"));
        }
    }
}

impl fmt::Display for Issues {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lines: Vec<String> = self.0.iter().map(|i| format!("  - {i}")).collect();
        write!(f, "{}", lines.join("\n"))
    }
}

impl std::error::Error for Issues {}

/// The physical range `[min, max]` of a value, in `unit`: what a real shearer's drum drive
/// cannot fall outside of. Each field's doc gives the reasons (`model::design`,
/// `scenario::fatigue`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Physical {
    pub min: f64,
    pub max: f64,
    /// The SI unit, `""` for a dimensionless value.
    pub unit: &'static str,
}

/// `[min, max]` in `unit`.
pub(super) const fn physical(min: f64, max: f64, unit: &'static str) -> Physical {
    Physical { min, max, unit }
}

impl fmt::Display for Physical {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let short = |v: f64| {
            if v != 0.0 && !(1e-3..1e4).contains(&v.abs()) {
                format!("{v:e}")
            } else {
                v.to_string()
            }
        };
        write!(f, "[{}, {}]", short(self.min), short(self.max))?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// A real value as an issue shows it: as Rust writes it (`0.000005`, `-0.0001`, `NaN`), but in
/// exponent form from 1e16 on and below 1e-15 (`1e300`, `2e-308`, not their 300 digits).
pub(super) fn real(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-15..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// How a value of an enum is written in the scenario file, e.g. `"planet"`.
pub(super) fn toml_repr<T: Serialize>(v: &T) -> String {
    toml::Value::try_from(v)
        .map(|v| v.to_string())
        .unwrap_or_else(|e| format!("<{e}>"))
}
