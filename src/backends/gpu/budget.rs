//! The loop budget of a dispatch and the steps per dispatch it allows.
//!
//! Lavapipe (Mesa's software Vulkan) silently ends every loop of an invocation once 65 535
//! loop passes have been made, counted over all its loops. A dispatch may therefore use at
//! most [`DISPATCH_BUDGET`] passes; the host derives the steps per dispatch from the
//! worst-case passes of `shaders/backends/run.wgsl` below, and the shader's step guard and budget
//! probe catch any dispatch that still ran out.
//!
//! Lavapipe runs a branch that no lane takes with every lane masked off: each loop inside it
//! still makes one pass, which counts. This is why the fatigue counts are switched by a
//! pipeline constant (`FATIGUE` in `shaders/backends/run.wgsl`), which removes their code from the
//! pipeline without them, and not by a uniform; measured with the step guard of
//! `tests/gpu.rs` (407 steps fit in 65 535 passes without fatigue, 390 with the switch a
//! uniform).
//!
//! # Worst-case loop passes
//!
//! A loop of k iterations is counted as k + 1 passes (the pass that leaves it). With N planets,
//! P_E and P_I tooth pairs per sun and ring mesh (`ceil(ε)`), K pulses and H the most passes
//! of the hardness loop ([`hardness_passes`]):
//!
//! - one evaluation (`evaluate`): the planet loop N + 1, each planet's two pair loops
//!   P_E + 1 and P_I + 1, the planet-derivative loop N + 1, the hardness loop H:
//!   `E = 2(N + 1) + N·(P_E + P_I + 2) + H`;
//! - recording a state: the compression check N + 1, the separation trackers N + 1, the peaks
//!   N + 1: `R = 3(N + 1)`;
//! - one step: a pass of the step loop 1, of the pulse cursor 1, four evaluations (stages 2–4
//!   and the new state's, which is the next step's first stage), the record:
//!   `per step = 2 + 4E + R`;
//! - once per dispatch: the closing pass of the step loop with its cursor pass, the first
//!   evaluation and its record, the cursor's advances K, the probe 2:
//!   `fixed = 4 + E + R + K`.
//!
//! With fatigue on L levels (`shaders/fatigue/record.wgsl`) recording a state also makes, per
//! state, the two planet loops 2(N + 1), two loops over the ended engagements per planet (at
//! most 4 and the pass that leaves) 10N, and per each of the 2N + 2 samples the closing pass
//! of its cycle loop and, amortised, one closed cycle (a cycle removes two stack points,
//! which were there at the start of the dispatch, at most 2L − 1, or were pushed in it, at
//! most one per sample): `F = 16N + 6` per state, and `(2N + 2)·L` once per dispatch.
//!
//! Steps per dispatch `S = floor((32 768 − fixed) / per step)`. The baseline (N = 4,
//! P_E = P_I = 2, one pulse, H = 2): E = 36, R = 15, per step 161, fixed 56, S = 203; with
//! fatigue on 64 levels F = 70, per step 231, fixed 766, S = 138.

/// Loop passes one dispatch may use: half of lavapipe's 65 535, a margin for the driver.
pub const DISPATCH_BUDGET: u64 = 32_768;

/// What bounds the loops of a chunk: the largest of each over its instances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoopBounds {
    pub planets: u64,
    pub pairs_sp: u64,
    pub pairs_pr: u64,
    pub pulses: u64,
    /// Most passes of one hardness loop ([`hardness_passes`]).
    pub hardness: u64,
    /// Fatigue levels L (0: no fatigue counts).
    pub fatigue_levels: u64,
}

impl LoopBounds {
    /// The larger of each bound.
    pub fn max(self, o: LoopBounds) -> LoopBounds {
        LoopBounds {
            planets: self.planets.max(o.planets),
            pairs_sp: self.pairs_sp.max(o.pairs_sp),
            pairs_pr: self.pairs_pr.max(o.pairs_pr),
            pulses: self.pulses.max(o.pulses),
            hardness: self.hardness.max(o.hardness),
            fatigue_levels: self.fatigue_levels.max(o.fatigue_levels),
        }
    }

    /// `E`: passes of one evaluation.
    pub fn per_evaluation(&self) -> u64 {
        let n = self.planets;
        2 * (n + 1) + n * (self.pairs_sp + self.pairs_pr + 2) + self.hardness
    }

    /// `R` (+ `F` with fatigue): passes of recording one state.
    pub fn per_record(&self) -> u64 {
        let n = self.planets;
        let fatigue = if self.fatigue_levels > 0 { 16 * n + 6 } else { 0 };
        3 * (n + 1) + fatigue
    }

    /// Passes per step.
    pub fn per_step(&self) -> u64 {
        2 + 4 * self.per_evaluation() + self.per_record()
    }

    /// Passes once per dispatch.
    pub fn fixed(&self) -> u64 {
        let residues = (2 * self.planets + 2) * self.fatigue_levels;
        4 + self.per_evaluation() + self.per_record() + self.pulses + residues
    }

    /// The most steps a dispatch may take within [`DISPATCH_BUDGET`] (at least 1).
    pub fn steps_per_dispatch(&self) -> u32 {
        let steps = DISPATCH_BUDGET.saturating_sub(self.fixed()) / self.per_step();
        steps.clamp(1, u32::MAX as u64) as u32
    }
}

/// Most passes of the hardness loop at any stage, for pulse corner steps `(start, end)`
/// sorted by start. From the cursor at pulse i (whose end is at or after the step n) the loop
/// visits the pulses from i on that start by the stage's step (at most n + 1 ≤ end_i + 1),
/// plus the pass that leaves: `max_i #{j ≥ i : start_j ≤ end_i + 1} + 1`, and 1 without pulses.
pub fn hardness_passes(corners: &[(i64, i64)]) -> u64 {
    let most = (0..corners.len())
        .map(|i| {
            corners[i..]
                .iter()
                .filter(|(start, _)| *start <= corners[i].1 + 1)
                .count()
        })
        .max()
        .unwrap_or(0);
    most as u64 + 1
}
