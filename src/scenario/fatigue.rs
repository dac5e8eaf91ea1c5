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

use super::issues::{physical, real, Issues, Physical};
use crate::fatigue::levels::{Levels, MAX_LEVELS};
use crate::fatigue::record::{check_extrapolation, FatigueConfig, ShaftsSn};
use crate::fatigue::sn::{MinerRule, ShaftSn, SnCurve, ToothSn, ISO6336_BENDING, ISO6336_CONTACT};
use crate::model::initial::Start;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// `[fatigue]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueSection {
    /// Levels `L` of every signal, 2 ..= 256; default 64. Level width `w = (hi − lo)/L`.
    #[serde(default = "default_levels")]
    pub levels: u32,
    pub range: FatigueRanges,
    /// Target life, h, in (0, 1e7] (1e7 h is 1141 years): a life below it is a failure.
    /// Needs tooth or shaft damage.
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

/// `[fatigue.range]`: `[lo, hi]` of each signal's levels, exactly two numbers, finite, within
/// ±[`MAX_RANGE_END`] and at least [`MIN_RANGE_WIDTH`] apart (`lo < hi`). Samples outside
/// are counted on the end levels and reported as clamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueRanges {
    /// Every sun–planet and planet–ring mesh force, and the tooth engagement peaks, N;
    /// `lo ≤ 0 < hi` (an engagement is the cycle from zero force to its peak).
    #[serde(deserialize_with = "pair")]
    pub mesh_n: [f64; 2],
    /// Sun-shaft torque `Ts`, N·m.
    #[serde(deserialize_with = "pair")]
    pub sun_shaft_nm: [f64; 2],
    /// Drum-shaft (carrier-to-drum) torque `Tc`, N·m.
    #[serde(deserialize_with = "pair")]
    pub drum_shaft_nm: [f64; 2],
}

/// Largest magnitude of a level range's end, N or N·m: a giganewton (or GN·m) is four
/// orders beyond the mesh forces and shaft torques of any shearer (the baseline's are 55 kN
/// and 70 kN·m), and the levels are placed in f32.
pub const MAX_RANGE_END: f64 = 1e9;

/// Smallest width `hi − lo` of a level range, N or N·m: a millinewton is no load range of a
/// drive train, and the f32 inverse level width stays finite.
pub const MIN_RANGE_WIDTH: f64 = 1e-3;

/// `[lo, hi]` as exactly two numbers: serde's fixed-size arrays would take the first two of a
/// longer TOML array and drop the rest.
fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 2]>::try_from(v.as_slice()).map_err(|_| D::Error::invalid_length(v.len(), &"an array [lo, hi] of 2 numbers"))
}

/// `[fatigue.tooth]`: tooth stresses from pair forces and the S–N curves, defaults from
/// ISO 6336-2/-3 with ISO 6336-5 for case-hardened steel, quality MQ
/// ([`ISO6336_BENDING`], [`ISO6336_CONTACT`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToothSection {
    /// Tooth-root bending stress per pair force `cF` (`σF = cF·F`), Pa/N, in [1, 1e7]
    /// (`YF·YS/(b·m)`: 2.6e3 for the baseline's 8 mm module and 120 mm face; the range
    /// brackets faces and modules from a millimetre to a metre). No default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_f: Option<f64>,
    /// Contact stress per square root of the pair force `cH` (`σH = cH·√F`, Hertz), Pa/√N,
    /// in [1e3, 1e9] (1.9e6 for the baseline). No default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_h: Option<f64>,
    /// Below the knee: `"original"` (no damage, default), `"elementary"` (slope continued) or
    /// `"haibach"` (slope `2k − 1`).
    #[serde(default)]
    pub miner: MinerRule,
    /// Bending S–N slope `k`, in [1, 50] (ISO 6336 and shaft steels lie between 3 and 20;
    /// above 50, `(σ/σlim)^k` is a step, not a curve); default 8.738.
    #[serde(default = "default_bending_k")]
    pub bending_k: f64,
    /// Bending knee, cycles, in [1e3, 1e11]; default 3e6.
    #[serde(default = "default_bending_n_knee")]
    pub bending_n_knee: f64,
    /// Bending stress at the knee `σFlim·Y_ST`, Pa, in [1e6, 1e10] (1 MPa to 10 GPa brackets
    /// every gear steel); default 1.0e9 (500 MPa × 2).
    #[serde(default = "default_bending_sigma_lim")]
    pub bending_sigma_lim: f64,
    /// Contact S–N slope `k`, in [1, 50]; default 13.22.
    #[serde(default = "default_contact_k")]
    pub contact_k: f64,
    /// Contact knee, cycles, in [1e3, 1e11]; default 5e7.
    #[serde(default = "default_contact_n_knee")]
    pub contact_n_knee: f64,
    /// Contact stress at the knee `σHlim`, Pa, in [1e6, 1e10]; default 1.5e9.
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
/// amplitudes Goodman-corrected for the cycle mean. All values finite, > 0 and in their
/// physical ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftSection {
    /// Shear stress per sun-shaft torque, Pa/(N·m) (`16/(π·d³)` for a solid shaft), in
    /// [1e-2, 1e8]: 2e3 for a 136 mm shaft, the range brackets diameters from 2 m to 4 mm.
    pub sun_shear_per_nm: f64,
    /// Shear stress per drum-shaft torque, Pa/(N·m), in [1e-2, 1e8].
    pub drum_shear_per_nm: f64,
    /// S–N slope `k` of the shear amplitude, in [1, 50].
    pub k: f64,
    /// Knee, cycles, in [1e3, 1e11] (shaft steels: 1e6 to 1e7).
    pub n_knee: f64,
    /// Endurance limit: the fully reversed shear amplitude at the knee, Pa, in [1e6, 1e10].
    pub endurance_limit: f64,
    /// Ultimate shear strength `τu` of the Goodman correction, Pa, in [1e6, 1e10] and above
    /// the endurance limit (a steel breaks above the stress it endures; shear strengths of
    /// shaft steels are 0.2 to 1.2 GPa).
    pub ultimate_strength: f64,
    /// Below the endurance limit: as in `[fatigue.tooth]`; default `"original"`.
    #[serde(default)]
    pub miner: MinerRule,
}

/// Records `field` unless it is finite, > 0 and within `range`.
fn positive_in(issues: &mut Issues, field: &str, v: f64, range: Physical) {
    issues.positive_in(format!("fatigue.{field}"), v, range);
}

/// Records a range that is not finite with `lo < hi`, or has an end beyond ±[`MAX_RANGE_END`],
/// or is narrower than [`MIN_RANGE_WIDTH`]; whether it is none of these.
fn range(issues: &mut Issues, field: &str, [lo, hi]: [f64; 2]) -> bool {
    let value = format!("[{}, {}]", real(lo), real(hi));
    let field = format!("fatigue.range.{field}");
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        issues.push(field, value, "must be [lo, hi], finite, with lo < hi");
        return false;
    }
    if lo.abs().max(hi.abs()) > MAX_RANGE_END || hi - lo < MIN_RANGE_WIDTH {
        let rule = format!(
            "must have its ends within ±{MAX_RANGE_END:e} (MAX_RANGE_END) and hi − lo ≥ \
             {MIN_RANGE_WIDTH:e} (MIN_RANGE_WIDTH), in N or N·m"
        );
        issues.push(field, value, rule);
        return false;
    }
    true
}

/// S–N slopes `k` (bending, contact, shaft): ISO 6336 and shaft steels lie between 3 and 20;
/// above 50, `(σ/σlim)^k` is a step, not a curve.
const SLOPE: Physical = physical(1.0, 50.0, "");
/// S–N knees, cycles: ISO 6336's are 3e6 (bending) and 5e7 (contact), shafts' 1e6 to 1e7.
const KNEE: Physical = physical(1e3, 1e11, "cycles");
/// Stresses at the knee, endurance limits and ultimate strengths, Pa: 1 MPa to 10 GPa brackets
/// every gear and shaft steel (σHlim 1.5 GPa, shear strengths 0.2 to 1.2 GPa).
const STRENGTH: Physical = physical(1e6, 1e10, "Pa");

/// Bending stress per pair force `cF`, Pa/N: `YF·YS/(b·m)`, 2.6e3 for the baseline's 8 mm
/// module and 120 mm face; 1 to 1e7 brackets faces and modules from a millimetre to a metre.
const C_F: Physical = physical(1.0, 1e7, "Pa/N");
/// Contact stress per √(pair force) `cH`, Pa/√N: 1.9e6 for the baseline.
const C_H: Physical = physical(1e3, 1e9, "Pa/√N");

impl ToothSection {
    /// The tooth S–N data, or the issues of its fields.
    fn sn(&self) -> Result<ToothSn, Issues> {
        let mut issues = Issues::default();
        let mut coefficient = |field: &str, v: Option<f64>, range: Physical, what: &str| match v {
            Some(v) => positive_in(&mut issues, field, v, range),
            None => issues.push(
                format!("fatigue.{field}"),
                "(missing)",
                format!("required for tooth damage, no default ({what})"),
            ),
        };
        coefficient("tooth.c_f", self.c_f, C_F, "bending stress per pair force, Pa/N");
        coefficient("tooth.c_h", self.c_h, C_H, "contact stress per √(pair force), Pa/√N");
        for (field, v, range) in [
            ("tooth.bending_k", self.bending_k, SLOPE),
            ("tooth.bending_n_knee", self.bending_n_knee, KNEE),
            ("tooth.bending_sigma_lim", self.bending_sigma_lim, STRENGTH),
            ("tooth.contact_k", self.contact_k, SLOPE),
            ("tooth.contact_n_knee", self.contact_n_knee, KNEE),
            ("tooth.contact_sigma_lim", self.contact_sigma_lim, STRENGTH),
        ] {
            positive_in(&mut issues, field, v, range);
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

/// Shear stress per shaft torque, Pa/(N·m): `16/(π·d³)` is 2e3 for a 136 mm solid shaft;
/// 1e-2 to 1e8 brackets diameters from 2 m down to 4 mm.
const SHEAR_PER_NM: Physical = physical(1e-2, 1e8, "Pa/(N·m)");

impl ShaftSection {
    /// The two shafts' S–N data, or the issues of its fields.
    fn sn(&self) -> Result<ShaftsSn, Issues> {
        let mut issues = Issues::default();
        for (field, v, range) in [
            ("shaft.sun_shear_per_nm", self.sun_shear_per_nm, SHEAR_PER_NM),
            ("shaft.drum_shear_per_nm", self.drum_shear_per_nm, SHEAR_PER_NM),
            ("shaft.k", self.k, SLOPE),
            ("shaft.n_knee", self.n_knee, KNEE),
            ("shaft.endurance_limit", self.endurance_limit, STRENGTH),
            ("shaft.ultimate_strength", self.ultimate_strength, STRENGTH),
        ] {
            positive_in(&mut issues, field, v, range);
        }
        if issues.is_empty() && self.ultimate_strength <= self.endurance_limit {
            let rule = format!(
                "must be above shaft.endurance_limit = {} Pa: a steel breaks above the stress \
                 it endures (the Goodman correction divides by 1 − τm/τu)",
                self.endurance_limit
            );
            issues.push("fatigue.shaft.ultimate_strength", self.ultimate_strength, rule);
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

/// Target lives, h: 1e7 h is 1141 years of cutting.
const TARGET_LIFE: Physical = physical(0.0, 1e7, "h");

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
            positive_in(&mut issues, "target_life_h", t, TARGET_LIFE);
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
