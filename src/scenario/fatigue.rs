//! The `[fatigue]` section: levels and ranges of the rainflow counts, and the S–N data of the
//! tooth and shaft damage (issue: fatigue library). [`FatigueSection::config`] turns it into
//! the library's [`FatigueConfig`].
//!
//! ```toml
//! [fatigue]
//! levels = 64                       # L per signal
//! target_life_h = 20000.0           # optional
//! [fatigue.range]
//! mesh_n = [0.0, 2.0e5]             # every mesh force and tooth peak, N
//! sun_shaft_nm = [-2.0e3, 8.0e3]    # sun-shaft torque Ts, N·m
//! drum_shaft_nm = [-5.0e4, 2.5e5]   # drum-shaft torque Tc, N·m
//! [fatigue.tooth]                   # tooth damage (cF, cH required; ISO 6336 defaults)
//! c_f = 4.0e3                       # Pa/N
//! c_h = 3.0e6                       # Pa/√N
//! [fatigue.shaft]                   # shaft damage
//! sun_shear_per_nm = 4.0e4          # Pa/(N·m)
//! drum_shear_per_nm = 1.5e3
//! k = 5.0
//! n_knee = 2.0e6
//! endurance_limit = 1.2e8           # Pa
//! ultimate_strength = 6.0e8         # Pa
//! ```

use super::issues::Issues;
use crate::fatigue::levels::{Levels, MAX_LEVELS};
use crate::fatigue::record::{check_extrapolation, FatigueConfig, ShaftsSn};
use crate::fatigue::sn::{MinerRule, ShaftSn, SnCurve, ToothSn, ISO6336_BENDING, ISO6336_CONTACT};
use crate::model::initial::Start;
use serde::{Deserialize, Serialize};

/// `[fatigue]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueSection {
    /// Levels `L` of every signal, 2 ..= 256; default 64. Level width `w = (hi − lo)/L`.
    #[serde(default = "default_levels")]
    pub levels: u32,
    pub range: FatigueRanges,
    /// Target life, h (finite, > 0): a life below it is a failure. Needs tooth or shaft damage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_life_h: Option<f64>,
    /// Tooth damage; absent: spectra only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tooth: Option<ToothSection>,
    /// Shaft damage; absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaft: Option<ShaftSection>,
}

fn default_levels() -> u32 {
    64
}

/// `[fatigue.range]`: `[lo, hi]` of each signal's levels (finite, `lo < hi`). Samples outside
/// are counted on the end levels and reported as clamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueRanges {
    /// Every sun–planet and planet–ring mesh force, and the tooth engagement peaks, N;
    /// `lo ≤ 0 < hi` (an engagement is the cycle from zero force to its peak).
    pub mesh_n: [f64; 2],
    /// Sun-shaft torque `Ts`, N·m.
    pub sun_shaft_nm: [f64; 2],
    /// Drum-shaft (carrier-to-drum) torque `Tc`, N·m.
    pub drum_shaft_nm: [f64; 2],
}

/// `[fatigue.tooth]`: tooth stresses from pair forces and the S–N curves, defaults from
/// ISO 6336-2/-3 with ISO 6336-5 for case-hardened steel, quality MQ
/// ([`ISO6336_BENDING`], [`ISO6336_CONTACT`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToothSection {
    /// Tooth-root bending stress per pair force `cF` (`σF = cF·F`), Pa/N, > 0. No default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_f: Option<f64>,
    /// Contact stress per square root of the pair force `cH` (`σH = cH·√F`, Hertz), Pa/√N,
    /// > 0. No default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_h: Option<f64>,
    /// Below the knee: `"original"` (no damage, default), `"elementary"` (slope continued) or
    /// `"haibach"` (slope `2k − 1`).
    #[serde(default)]
    pub miner: MinerRule,
    /// Bending S–N slope `k`; default 8.738.
    #[serde(default = "default_bending_k")]
    pub bending_k: f64,
    /// Bending knee, cycles; default 3e6.
    #[serde(default = "default_bending_n_knee")]
    pub bending_n_knee: f64,
    /// Bending stress at the knee `σFlim·Y_ST`, Pa; default 1.0e9 (500 MPa × 2).
    #[serde(default = "default_bending_sigma_lim")]
    pub bending_sigma_lim: f64,
    /// Contact S–N slope `k`; default 13.22.
    #[serde(default = "default_contact_k")]
    pub contact_k: f64,
    /// Contact knee, cycles; default 5e7.
    #[serde(default = "default_contact_n_knee")]
    pub contact_n_knee: f64,
    /// Contact stress at the knee `σHlim`, Pa; default 1.5e9.
    #[serde(default = "default_contact_sigma_lim")]
    pub contact_sigma_lim: f64,
}

fn default_bending_k() -> f64 {
    ISO6336_BENDING.k
}
fn default_bending_n_knee() -> f64 {
    ISO6336_BENDING.n_knee
}
fn default_bending_sigma_lim() -> f64 {
    ISO6336_BENDING.limit
}
fn default_contact_k() -> f64 {
    ISO6336_CONTACT.k
}
fn default_contact_n_knee() -> f64 {
    ISO6336_CONTACT.n_knee
}
fn default_contact_sigma_lim() -> f64 {
    ISO6336_CONTACT.limit
}

/// `[fatigue.shaft]`: torsional fatigue of the sun and drum shafts from their rainflow cycles,
/// amplitudes Goodman-corrected for the cycle mean. All values finite and > 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftSection {
    /// Shear stress per sun-shaft torque, Pa/(N·m) (`16/(π·d³)` for a solid shaft).
    pub sun_shear_per_nm: f64,
    /// Shear stress per drum-shaft torque, Pa/(N·m).
    pub drum_shear_per_nm: f64,
    /// S–N slope `k` of the shear amplitude.
    pub k: f64,
    /// Knee, cycles.
    pub n_knee: f64,
    /// Endurance limit: the fully reversed shear amplitude at the knee, Pa.
    pub endurance_limit: f64,
    /// Ultimate shear strength `τu` of the Goodman correction, Pa.
    pub ultimate_strength: f64,
    /// Below the endurance limit: as in `[fatigue.tooth]`; default `"original"`.
    #[serde(default)]
    pub miner: MinerRule,
}

/// Records `field` unless it is finite and > 0.
fn positive(issues: &mut Issues, field: &str, v: f64) {
    issues.positive(format!("fatigue.{field}"), v);
}

/// Records a range that is not finite with `lo < hi`; whether it is.
fn range(issues: &mut Issues, field: &str, [lo, hi]: [f64; 2]) -> bool {
    let ok = lo.is_finite() && hi.is_finite() && lo < hi;
    if !ok {
        issues.push(
            format!("fatigue.range.{field}"),
            format!("[{lo}, {hi}]"),
            "must be [lo, hi], finite, with lo < hi",
        );
    }
    ok
}

impl ToothSection {
    /// The tooth S–N data, or the issues of its fields.
    fn sn(&self) -> Result<ToothSn, Issues> {
        let mut issues = Issues::default();
        let mut coefficient = |field: &str, v: Option<f64>, what: &str| match v {
            Some(v) => positive(&mut issues, field, v),
            None => issues.push(
                format!("fatigue.{field}"),
                "(missing)",
                format!("required for tooth damage, no default ({what})"),
            ),
        };
        coefficient("tooth.c_f", self.c_f, "bending stress per pair force, Pa/N");
        coefficient("tooth.c_h", self.c_h, "contact stress per √(pair force), Pa/√N");
        for (field, v) in [
            ("tooth.bending_k", self.bending_k),
            ("tooth.bending_n_knee", self.bending_n_knee),
            ("tooth.bending_sigma_lim", self.bending_sigma_lim),
            ("tooth.contact_k", self.contact_k),
            ("tooth.contact_n_knee", self.contact_n_knee),
            ("tooth.contact_sigma_lim", self.contact_sigma_lim),
        ] {
            positive(&mut issues, field, v);
        }
        match (self.c_f, self.c_h) {
            (Some(c_f), Some(c_h)) if issues.is_empty() => Ok(ToothSn {
                c_f,
                c_h,
                bending: SnCurve {
                    k: self.bending_k,
                    n_knee: self.bending_n_knee,
                    limit: self.bending_sigma_lim,
                    miner: self.miner,
                },
                contact: SnCurve {
                    k: self.contact_k,
                    n_knee: self.contact_n_knee,
                    limit: self.contact_sigma_lim,
                    miner: self.miner,
                },
            }),
            _ => Err(issues),
        }
    }
}

impl ShaftSection {
    /// The two shafts' S–N data, or the issues of its fields.
    fn sn(&self) -> Result<ShaftsSn, Issues> {
        let mut issues = Issues::default();
        for (field, v) in [
            ("shaft.sun_shear_per_nm", self.sun_shear_per_nm),
            ("shaft.drum_shear_per_nm", self.drum_shear_per_nm),
            ("shaft.k", self.k),
            ("shaft.n_knee", self.n_knee),
            ("shaft.endurance_limit", self.endurance_limit),
            ("shaft.ultimate_strength", self.ultimate_strength),
        ] {
            positive(&mut issues, field, v);
        }
        if !issues.is_empty() {
            return Err(issues);
        }
        let shaft = |shear: f64| ShaftSn {
            shear,
            curve: SnCurve {
                k: self.k,
                n_knee: self.n_knee,
                limit: self.endurance_limit,
                miner: self.miner,
            },
            ultimate: self.ultimate_strength,
        };
        Ok(ShaftsSn {
            sun: shaft(self.sun_shear_per_nm),
            drum: shaft(self.drum_shear_per_nm),
        })
    }
}

impl FatigueSection {
    /// Whether damage (and so lives) is asked for: a `[fatigue.tooth]` or `[fatigue.shaft]`.
    pub fn asks_damage(&self) -> bool {
        self.tooth.is_some() || self.shaft.is_some()
    }

    /// Every broken rule of the section, in field order, plus the window rule: lives cannot be
    /// extrapolated from a window beginning at `t_from` (s; a study's `t_from`, else the
    /// window start) inside the synchronous start's transient.
    pub fn validate(&self, start: Start, t_from: f64) -> Issues {
        let mut issues = match self.config() {
            Ok(_) => Issues::default(),
            Err(issues) => issues,
        };
        if self.asks_damage() {
            if let Err(e) = check_extrapolation(start, t_from) {
                issues.push("study.t_from", t_from, e.to_string());
            }
        }
        issues
    }

    /// The library configuration, or every issue of the section's own values.
    pub fn config(&self) -> Result<FatigueConfig, Issues> {
        let mut issues = Issues::default();
        if !(2..=MAX_LEVELS).contains(&self.levels) {
            issues.push(
                "fatigue.levels",
                self.levels,
                format!("must be within 2 ..= {MAX_LEVELS}"),
            );
        }
        let r = &self.range;
        if range(&mut issues, "mesh_n", r.mesh_n) && !(r.mesh_n[0] <= 0.0 && r.mesh_n[1] > 0.0) {
            issues.push(
                "fatigue.range.mesh_n",
                format!("[{}, {}]", r.mesh_n[0], r.mesh_n[1]),
                "must contain zero force, lo ≤ 0 < hi (engagements are cycles from zero)",
            );
        }
        range(&mut issues, "sun_shaft_nm", r.sun_shaft_nm);
        range(&mut issues, "drum_shaft_nm", r.drum_shaft_nm);
        if let Some(t) = self.target_life_h {
            positive(&mut issues, "target_life_h", t);
            if !self.asks_damage() {
                issues.push(
                    "fatigue.target_life_h",
                    t,
                    "needs damage: give [fatigue.tooth] or [fatigue.shaft]",
                );
            }
        }
        let tooth = self.tooth.as_ref().map(ToothSection::sn).transpose();
        let shafts = self.shaft.as_ref().map(ShaftSection::sn).transpose();
        for e in [tooth.as_ref().err(), shafts.as_ref().err()].into_iter().flatten() {
            issues.0.extend(e.0.iter().cloned());
        }
        if !issues.is_empty() {
            return Err(issues);
        }
        let levels = |[lo, hi]: [f64; 2]| Levels::new(lo, hi, self.levels).expect("levels and range checked");
        Ok(FatigueConfig {
            mesh: levels(r.mesh_n),
            sun_shaft: levels(r.sun_shaft_nm),
            drum_shaft: levels(r.drum_shaft_nm),
            tooth: tooth.expect("checked"),
            shafts: shafts.expect("checked"),
        })
    }
}
