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

/// A real value as an issue shows it: as Rust writes it (`0.000005`, `-0.0001`, `NaN`), but in
/// exponent form from 1e16 on (`1e300`, not its 301 digits).
pub(super) fn real(v: f64) -> String {
    if v.is_finite() && v.abs() >= 1e16 {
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
