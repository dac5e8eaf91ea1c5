//! Streaming rainflow counting on a level sequence (issue: fatigue library, item 1): the
//! rainflow counting of ASTM E1049-85 (reapproved 2017), *Standard Practices for Cycle
//! Counting in Fatigue Analysis*, §5.4.4, in its four-point form: a cycle closes when a range
//! is enclosed by both its neighbours, and what never closes (the residue) counts as half
//! cycles, as in the standard's last step. The standard's worked example counts identically
//! (`tests/fatigue.rs`).
//!
//! The state is the residue: the turning points not yet closed, oldest first, the last one
//! tentative (the excursion in progress). For each sample's level `q` (CPU and WGSL twins do
//! exactly this):
//!
//! 1. `q` equal to the last point: nothing (repeated levels merge).
//! 2. With two or more points, `q` continuing the last excursion's direction replaces the
//!    last point; otherwise `q` is pushed (a reversal makes the last point a turning point).
//! 3. While there are four or more points `s1 s2 s3 s4` on top: if the inner range `|s2 − s3|`
//!    is at most both outer ranges `|s1 − s2|` and `|s3 − s4|`, count one full cycle `s2–s3`
//!    and remove `s2`, `s3`.
//!
//! At the end of the window the residue's consecutive ranges count as half cycles. Rule 3 may
//! decide on the tentative last point: it only moves outwards, so an outer range already large
//! enough stays so.
//!
//! The state is nothing but the residue, so counting can stop after any sample and resume
//! from the stored residue (across GPU dispatches, or a GPU count finished on the CPU).

use super::histogram::CycleHistogram;
use super::levels::{Levels, MAX_LEVELS};

/// Slots of the residue stack: `2·MAX_LEVELS`, the `2L` that `L` levels need. After rule 3
/// no top four points close, and since every four-point test ran when its points were on
/// top, none anywhere: the residue's ranges rise strictly, then fall strictly, with at most
/// one tie at the top. Ranges lie in `1 ..= L − 1`, so the residue holds at most
/// `(L − 1) + 1 + (L − 2)` ranges, i.e. `2L − 1` points; one more is pushed before rule 3
/// runs, hence `2L` slots. A counter on `L` levels uses the first `2L`.
pub const STACK: usize = 2 * MAX_LEVELS as usize;

/// The residue of a streaming rainflow count: `len` level indices in `stack[..len]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rainflow {
    stack: [u8; STACK],
    len: u16,
}

impl Default for Rainflow {
    fn default() -> Self {
        Rainflow::new()
    }
}

/// A stored residue that no count can leave behind.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResidueError {
    #[error("residue of {len} points exceeds the {STACK} slots")]
    TooLong { len: usize },
    #[error("residue point {at} is no turning point: it repeats the level before or continues its direction")]
    NotTurning { at: usize },
    #[error("residue points {at} ..= {last} still close a cycle by the four-point rule", last = at + 3)]
    Closable { at: usize },
}

impl Rainflow {
    /// An empty residue.
    pub const fn new() -> Rainflow {
        Rainflow {
            stack: [0; STACK],
            len: 0,
        }
    }

    /// Resumes from a stored residue (as [`Rainflow::residue`] gave it), checked to be one.
    pub fn from_residue(points: &[u8]) -> Result<Rainflow, ResidueError> {
        if points.len() > STACK {
            return Err(ResidueError::TooLong { len: points.len() });
        }
        let repeats = points.windows(2).position(|w| w[0] == w[1]);
        let continues = || points.windows(3).position(|w| (w[1] > w[0]) == (w[2] > w[1]));
        if let Some(at) = repeats.or_else(continues) {
            return Err(ResidueError::NotTurning { at: at + 1 });
        }
        if let Some(at) = points.windows(4).position(closes) {
            return Err(ResidueError::Closable { at });
        }
        let mut rf = Rainflow::new();
        rf.stack[..points.len()].copy_from_slice(points);
        rf.len = points.len() as u16;
        Ok(rf)
    }

    /// The residue, oldest point first (the last one is the excursion in progress).
    pub fn residue(&self) -> &[u8] {
        &self.stack[..self.len as usize]
    }

    /// Takes the next sample's level `q` (`< L` of `hist`), counting closed cycles into `hist`.
    #[inline]
    pub fn push(&mut self, q: u32, hist: &mut CycleHistogram) {
        debug_assert!(q < hist.levels(), "level {q} of {} levels", hist.levels());
        let q = q as u8;
        let n = self.len as usize;
        if n > 0 && self.stack[n - 1] == q {
            return;
        }
        if n >= 2 && (self.stack[n - 1] > self.stack[n - 2]) == (q > self.stack[n - 1]) {
            self.stack[n - 1] = q;
        } else {
            self.stack[n] = q;
            self.len += 1;
        }
        self.close_cycles(hist);
    }

    /// Rule 3: closes cycles on the top four points while the four-point rule allows.
    #[inline]
    fn close_cycles(&mut self, hist: &mut CycleHistogram) {
        while self.len >= 4 {
            let n = self.len as usize;
            let top = &self.stack[n - 4..n];
            if !closes(top) {
                break;
            }
            hist.add(u32::from(top[1]), u32::from(top[2]), 2);
            self.stack[n - 3] = self.stack[n - 1];
            self.len -= 2;
        }
        debug_assert!(2 * hist.levels() as usize > self.len as usize, "residue beyond 2L − 1");
    }

    /// Ends the count: each range of the residue is half a cycle (ASTM E1049-85 §5.4.4).
    pub fn finish(self, hist: &mut CycleHistogram) {
        for w in self.residue().windows(2) {
            hist.add(u32::from(w[0]), u32::from(w[1]), 1);
        }
    }
}

/// The four-point rule on `s1 s2 s3 s4`: the inner range is at most both outer ranges.
#[inline]
fn closes(s: &[u8]) -> bool {
    let inner = s[1].abs_diff(s[2]);
    inner <= s[0].abs_diff(s[1]) && inner <= s[2].abs_diff(s[3])
}

/// What a rainflow count of one signal gives: its levels, cycles and clamped samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalCycles {
    pub levels: Levels,
    pub hist: CycleHistogram,
    /// Samples outside `[lo, hi]`, counted on the end levels.
    pub clamped: u64,
}

/// A signal's rainflow count in progress: quantiser, residue, histogram and clamp count.
#[derive(Debug, Clone, PartialEq)]
pub struct RainflowCounter {
    state: Rainflow,
    cycles: SignalCycles,
}

impl RainflowCounter {
    pub fn new(levels: Levels) -> RainflowCounter {
        RainflowCounter {
            state: Rainflow::new(),
            cycles: SignalCycles {
                levels,
                hist: CycleHistogram::new(levels.count()),
                clamped: 0,
            },
        }
    }

    /// Takes the next sample `x` (SI), quantised in f32.
    #[inline]
    pub fn record(&mut self, x: f64) {
        let q = self.cycles.levels.quantise(x as f32);
        self.cycles.clamped += u64::from(q.clamped);
        self.state.push(q.level, &mut self.cycles.hist);
    }

    /// The residue so far.
    pub fn state(&self) -> &Rainflow {
        &self.state
    }

    /// Ends the count, the residue as half cycles.
    pub fn finish(self) -> SignalCycles {
        let mut cycles = self.cycles;
        self.state.finish(&mut cycles.hist);
        cycles
    }
}
