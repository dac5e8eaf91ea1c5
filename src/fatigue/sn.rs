//! S–N curves and Miner damage (issue: fatigue library, item 3).
//!
//! A curve gives the cycles to failure `N = N_knee·(s_lim/s)^k` for a stress `s ≥ s_lim`;
//! below the knee the Miner rule decides. The damage of one cycle is `1/N` (Palmgren–Miner).
//! The ISO 6336 defaults are for case-hardened steel of material quality MQ.

use super::histogram::CycleHistogram;
use super::levels::Levels;
use libm::pow;
use serde::{Deserialize, Serialize};

/// What a stress below the knee does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MinerRule {
    /// Original Miner: no damage below the knee (an endurance limit).
    #[default]
    Original,
    /// Elementary Miner: the slope `k` continued below the knee.
    Elementary,
    /// Haibach: slope `2k − 1` below the knee.
    Haibach,
}

/// `N = N_knee·(limit/s)^k` for `s ≥ limit`, the Miner rule below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnCurve {
    /// Slope exponent `k`.
    pub k: f64,
    /// Cycles at the knee `N_knee`.
    pub n_knee: f64,
    /// Stress at the knee (the endurance limit), Pa.
    pub limit: f64,
    pub miner: MinerRule,
}

/// Tooth-root bending, ISO 6336-3:2019 with ISO 6336-5:2016: nominal stress number
/// `σFlim = 500 MPa` (case-hardened, MQ) times `Y_ST = 2` gives the knee stress 1000 MPa; the
/// life factor `Y_NT` falls from 2.5 at 10³ cycles to 1 at the knee `3·10⁶`, so
/// `k = ln(3·10⁶/10³)/ln 2.5 = 8.738`.
pub const ISO6336_BENDING: SnCurve = SnCurve {
    k: 8.738,
    n_knee: 3e6,
    limit: 1.0e9,
    miner: MinerRule::Original,
};

/// Flank contact (pitting), ISO 6336-2:2019 with ISO 6336-5:2016: `σHlim = 1500 MPa`
/// (case-hardened, MQ); the life factor `Z_NT` falls from 1.6 at 10⁵ cycles to 1 at the knee
/// `5·10⁷`, so `k = ln(5·10⁷/10⁵)/ln 1.6 = 13.22`.
pub const ISO6336_CONTACT: SnCurve = SnCurve {
    k: 13.22,
    n_knee: 5e7,
    limit: 1.5e9,
    miner: MinerRule::Original,
};

impl SnCurve {
    /// Cycles to failure at stress `s > 0`, Pa (+inf where the rule gives no damage).
    pub fn cycles_to_failure(&self, s: f64) -> f64 {
        let ratio = self.limit / s;
        if s >= self.limit {
            return self.n_knee * pow(ratio, self.k);
        }
        match self.miner {
            MinerRule::Original => f64::INFINITY,
            MinerRule::Elementary => self.n_knee * pow(ratio, self.k),
            MinerRule::Haibach => self.n_knee * pow(ratio, 2.0 * self.k - 1.0),
        }
    }

    /// Miner damage `1/N` of one cycle at stress `s`, Pa (0 for `s ≤ 0`).
    pub fn damage(&self, s: f64) -> f64 {
        if s > 0.0 {
            1.0 / self.cycles_to_failure(s)
        } else {
            0.0
        }
    }
}

/// Tooth stresses from pair forces and the two tooth S–N curves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothSn {
    /// Bending stress per pair force `cF`: `σF = cF·F`, Pa/N.
    pub c_f: f64,
    /// Hertzian contact stress per square root of the pair force `cH`: `σH = cH·√F`, Pa/√N.
    pub c_h: f64,
    pub bending: SnCurve,
    pub contact: SnCurve,
}

impl ToothSn {
    /// Damage of one pulsating bending cycle `0 → cF·F`.
    pub fn bending_damage(&self, force: f64) -> f64 {
        self.bending.damage(self.c_f * force)
    }

    /// Damage of one fully loaded contact `cH·√F`.
    pub fn contact_damage(&self, force: f64) -> f64 {
        self.contact.damage(self.c_h * force.max(0.0).sqrt())
    }

    /// Damage of one reversed bending cycle of a planet tooth, loaded `f_sun` on its sun flank
    /// and `f_ring` on its ring flank: range `cF·(F_sun + F_ring)`.
    pub fn reversed_bending_damage(&self, f_sun: f64, f_ring: f64) -> f64 {
        self.bending.damage(self.c_f * (f_sun + f_ring))
    }
}

/// Goodman equivalent fully reversed amplitude `τa/(1 − |τm|/τu)` of a cycle of amplitude
/// `τa` about mean `τm`, ultimate strength `τu` (Pa; +inf when `|τm| ≥ τu`, a static failure).
/// Torsion: the sign of the mean shear does not matter.
pub fn goodman_amplitude(amplitude: f64, mean: f64, ultimate: f64) -> f64 {
    let margin = 1.0 - mean.abs() / ultimate;
    if margin > 0.0 {
        amplitude / margin
    } else {
        f64::INFINITY
    }
}

/// A shaft's shear stress per torque and its S–N curve on Goodman-corrected amplitudes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftSn {
    /// Shear stress per shaft torque, Pa/(N·m) (`16/(π·d³)` for a solid shaft of diameter d).
    pub shear: f64,
    /// S–N curve of the fully reversed shear amplitude (its limit: the endurance limit).
    pub curve: SnCurve,
    /// Ultimate shear strength `τu`, Pa.
    pub ultimate: f64,
}

impl ShaftSn {
    /// Damage of one torque cycle of range `range` about `mean`, N·m.
    pub fn cycle_damage(&self, range: f64, mean: f64) -> f64 {
        let amplitude = self.shear * range / 2.0;
        self.curve
            .damage(goodman_amplitude(amplitude, self.shear * mean, self.ultimate))
    }

    /// Miner sum of a torque signal's rainflow cycles on `levels`, each cell the cycle
    /// between the midpoints of its two levels ([`Levels::range_of`], [`Levels::mean_of`]).
    pub fn damage(&self, hist: &CycleHistogram, levels: &Levels) -> f64 {
        hist.cells()
            .map(|c| {
                let (range, mean) = (levels.range_of(c.range_level), levels.mean_of(c.mean_level2));
                c.halves as f64 / 2.0 * self.cycle_damage(range, mean)
            })
            .sum()
    }
}
