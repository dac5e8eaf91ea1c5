//! The load levels a signal is counted on: `L` equal levels over a per-signal range
//! `[lo, hi]` (issue: fatigue library, item 1).
//!
//! A sample `x` falls on level `q = clamp(floor((x − lo)·inv_w), 0, L − 1)`, evaluated in f32
//! with `lo` and `inv_w = L/(hi − lo)` rounded to f32 on the host. The expression is a
//! subtraction followed by a multiplication, never `x·inv_w − lo·inv_w`: a GPU driver may fuse
//! an `a·b + c` into one rounding, and the CPU and WGSL twins must agree level for level.

/// Most levels a signal may have: level indices fit a `u8` (the rainflow stack holds them).
pub const MAX_LEVELS: u32 = 256;

/// Why a level definition cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LevelsError {
    #[error("{count} levels: must be within 2 ..= {MAX_LEVELS}")]
    Count { count: u32 },
    #[error("range [{lo}, {hi}]: both ends must be finite with lo < hi")]
    Range { lo: f64, hi: f64 },
}

/// A sample's level, and whether it lay outside the range (then it sits on the end level).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quantised {
    pub level: u32,
    pub clamped: bool,
}

/// `L` levels of width `w = (hi − lo)/L` over `[lo, hi]` (SI units of the signal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levels {
    lo: f64,
    hi: f64,
    count: u32,
    /// `lo` rounded to f32 (what the quantiser, CPU or WGSL, subtracts).
    lo_f32: f32,
    /// `L/(hi − lo)` computed in f64 and rounded to f32 (what the quantiser multiplies by).
    inv_w_f32: f32,
}

impl Levels {
    /// `count` levels over `[lo, hi]`.
    pub fn new(lo: f64, hi: f64, count: u32) -> Result<Levels, LevelsError> {
        if !(2..=MAX_LEVELS).contains(&count) {
            return Err(LevelsError::Count { count });
        }
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(LevelsError::Range { lo, hi });
        }
        Ok(Levels {
            lo,
            hi,
            count,
            lo_f32: lo as f32,
            inv_w_f32: (f64::from(count) / (hi - lo)) as f32,
        })
    }

    /// Number of levels `L`.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Lower end of the range.
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// Upper end of the range.
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// Level width `w = (hi − lo)/L`.
    pub fn width(&self) -> f64 {
        (self.hi - self.lo) / f64::from(self.count)
    }

    /// The f32 constants `(lo, inv_w)` the quantiser uses (for the WGSL twin's uniforms).
    pub fn f32_constants(&self) -> (f32, f32) {
        (self.lo_f32, self.inv_w_f32)
    }

    /// The level of sample `x` (finite): `clamp(floor((x − lo)·inv_w), 0, L − 1)` in f32.
    #[inline]
    pub fn quantise(&self, x: f32) -> Quantised {
        let t = ((x - self.lo_f32) * self.inv_w_f32).floor();
        let top = (self.count - 1) as f32;
        if t < 0.0 {
            Quantised {
                level: 0,
                clamped: true,
            }
        } else if t > top {
            Quantised {
                level: self.count - 1,
                clamped: true,
            }
        } else {
            Quantised {
                level: t as u32,
                clamped: false,
            }
        }
    }

    /// Range `r·w` of the cycle between the midpoints `lo + (q + ½)·w` of two levels
    /// `r = range_level` apart: the range a histogram cell stands for.
    pub fn range_of(&self, range_level: u32) -> f64 {
        f64::from(range_level) * self.width()
    }

    /// Mean `lo + (m2 + 1)·w/2` of the cycle between the midpoints of levels `a` and `b` with
    /// `a + b = m2 = mean_level2`: the mean a histogram cell stands for.
    pub fn mean_of(&self, mean_level2: u32) -> f64 {
        self.lo + f64::from(mean_level2 + 1) * self.width() / 2.0
    }
}
