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
//! P_E and P_I tooth pairs per sun and ring mesh (`ceil(ε)`, P the larger), K pulses, H the
//! most passes of the hardness loop ([`hardness_passes`]) and C the most pulse corners inside
//! one step ([`corners_per_step`]); S = `MAX_EVENT_SPLITS`, I = `ROOT_ITERATIONS` (issue 11):
//!
//! - a held evaluation (`evaluate`): the planet loop N + 1, each planet's two pair loops
//!   P_E + 1 and P_I + 1, the planet-derivative loop N + 1, the hardness loop H:
//!   `Eh = 2(N + 1) + N·(P_E + P_I + 2) + H`; a natural one also finds each mesh's segment,
//!   one more loop per mesh: `En = Eh + N·(P_E + P_I + 2)`;
//! - an exit function (`exit_value`): at most one pair loop, `X = P + 1`;
//! - the first exit (`first_exit`): the two loops over the meshes 3 + 2(N + 1), per mesh the
//!   loop over its exit bits (at most 1 + 2P can be set: a position leaves one way, a pair by
//!   both its tests) 2N(2 + 2P), two exit functions per bit and for the floor
//!   2X·(2N(1 + 2P) + 1), the Illinois loop I + 1 with one exit function per pass:
//!   `F = 3 + 2(N + 1) + 2N(2 + 2P) + 2X·(2N(1 + 2P) + 1) + I + 1 + I·X`;
//! - one step (`advance_step`): a loop with one evaluation per pass (each counted as a
//!   natural one, En + 1). Its passes: per sub-step three stages and the end, at most
//!   S + 1 + C sub-steps and S redone ones to an exit; per exit the evaluation past it and the
//!   next first stage, per corner the next first stage, the next step's first stage; per
//!   accepted piece (at most S + 1 + C) a probe per refined quantity, Q = 2N + 6 at most:
//!   `V = 4(S + 1 + C) + 4S + 2S + C + 1 + Q(S + 1 + C)` passes. Besides the evaluations: S
//!   exits located F, per piece the two quantity loops 2(N + 1), the loop offering its off-grid
//!   values Q + 1, the bracket scan Q + 1 resumed after each probe, a quantity loop N + 1 per
//!   probe; the corner loop H per sub-step and 3H at the step's end; the record
//!   `R = 3(N + 1)`; the dispatch loop's pass:
//!   `per step = V(En + 1) + S·F + (S + 1 + C)(2(N + 1) + 2(Q + 1) + Q(N + 1)) + (2S + 1 + C)H
//!   + 3H + R + 1`;
//! - once per dispatch: the closing pass of the step loop, the cursor's advances K, the first
//!   corner loop H, the first (natural) evaluation and its record, the probe 2:
//!   `fixed = 3 + K + H + En + R`.
//!
//! With fatigue on L levels (`shaders/fatigue/record.wgsl`) recording a state also makes, per
//! state, the two planet loops 2(N + 1), two loops over the ended engagements per planet (at
//! most 4 and the pass that leaves) 10N, and per each of the 2N + 2 samples the closing pass
//! of its cycle loop and, amortised, one closed cycle (a cycle removes two stack points,
//! which were there at the start of the dispatch, at most 2L − 1, or were pushed in it, at
//! most one per sample): `F = 16N + 6` per state, and `(2N + 2)·L` once per dispatch.
//!
//! Steps per dispatch `S = floor((32 768 − fixed) / per step)`. The baseline (N = 4,
//! P_E = P_I = 2, one pulse with its corners on the grid, H = 2, C = 0): Eh = 36, En = 60,
//! X = 3, F = 332, V = 115, R = 15, per step 8 933, fixed 81, S = 3; with fatigue on 64 levels
//! per step 9 003, fixed 791, S = 3. The bound is the worst case (every exit taken, every
//! quantity refined, issue 11): before the sub-steps it was 161 per step and S = 203, about
//! what a step without an exit still makes.

use crate::backends::cpu::step::{MAX_EVENT_SPLITS, ROOT_ITERATIONS};
use crate::model::load::{Pulse, GRID_SNAP_STEPS};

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
    /// Most pulse corners inside one step ([`corners_per_step`]).
    pub corners: u64,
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
            corners: self.corners.max(o.corners),
            fatigue_levels: self.fatigue_levels.max(o.fatigue_levels),
        }
    }

    /// `Eh`: passes of one held evaluation.
    pub fn per_evaluation(&self) -> u64 {
        let n = self.planets;
        2 * (n + 1) + n * (self.pairs_sp + self.pairs_pr + 2) + self.hardness
    }

    /// `En`: passes of one natural evaluation (each mesh's segment found too).
    pub fn per_natural_evaluation(&self) -> u64 {
        self.per_evaluation() + self.planets * (self.pairs_sp + self.pairs_pr + 2)
    }

    /// `F`: passes of locating the first exit of a sub-step.
    pub fn per_first_exit(&self) -> u64 {
        let n = self.planets;
        let p = self.pairs_sp.max(self.pairs_pr);
        let x = p + 1;
        let i = ROOT_ITERATIONS as u64;
        3 + 2 * (n + 1) + 2 * n * (2 + 2 * p) + 2 * x * (2 * n * (1 + 2 * p) + 1) + i + 1 + i * x
    }

    /// `V`: the most evaluations (passes of its loop) one step makes.
    pub fn evaluations_per_step(&self) -> u64 {
        let s = MAX_EVENT_SPLITS as u64;
        let c = self.corners;
        let q = 2 * self.planets + 6;
        4 * (s + 1 + c) + 4 * s + 2 * s + c + 1 + q * (s + 1 + c)
    }

    /// `R` (+ `F` with fatigue): passes of recording one state.
    pub fn per_record(&self) -> u64 {
        let n = self.planets;
        let fatigue = if self.fatigue_levels > 0 { 16 * n + 6 } else { 0 };
        3 * (n + 1) + fatigue
    }

    /// Passes per step.
    pub fn per_step(&self) -> u64 {
        let (n, h) = (self.planets, self.hardness);
        let s = MAX_EVENT_SPLITS as u64;
        let c = self.corners;
        let q = 2 * n + 6;
        self.evaluations_per_step() * (self.per_natural_evaluation() + 1)
            + s * self.per_first_exit()
            + (s + 1 + c) * (2 * (n + 1) + 2 * (q + 1) + q * (n + 1))
            + (2 * s + 1 + c) * h
            + 3 * h
            + self.per_record()
            + 1
    }

    /// Passes once per dispatch.
    pub fn fixed(&self) -> u64 {
        let residues = (2 * self.planets + 2) * self.fatigue_levels;
        3 + self.pulses + self.hardness + self.per_natural_evaluation() + self.per_record() + residues
    }

    /// The most steps a dispatch may take within [`DISPATCH_BUDGET`] (at least 1).
    pub fn steps_per_dispatch(&self) -> u32 {
        let steps = DISPATCH_BUDGET.saturating_sub(self.fixed()) / self.per_step();
        steps.clamp(1, u32::MAX as u64) as u32
    }
}

/// `C`: the most pulse corners strictly inside one step, from every pulse's corner times in
/// steps ([`Pulse::corners`] of step 0), corners within `GRID_SNAP_STEPS` of each other or of
/// a grid point counted as there.
pub fn corners_per_step(pulses: &[Pulse]) -> u64 {
    let mut times: Vec<f64> = pulses
        .iter()
        .flat_map(|q| q.corners(0).into_iter().flatten())
        .filter(|t| (t - t.round()).abs() > GRID_SNAP_STEPS)
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= GRID_SNAP_STEPS);
    let mut most = 0;
    let mut i = 0;
    while i < times.len() {
        let step = times[i].floor();
        let j = times[i..].iter().take_while(|t| t.floor() == step).count();
        most = most.max(j as u64);
        i += j;
    }
    most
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
