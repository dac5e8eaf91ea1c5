//! The fatigue counts of a chunk on the GPU, host side (`shaders/fatigue/record.wgsl` and the files
//! it builds on; issue: fatigue spectra, item 5): the control uniform from a
//! [`FatigueConfig`], the initial per-instance buffers, the bound that keeps every u32
//! histogram cell below 2³² between two read-backs, and the end of the window, which the
//! host does exactly as [`InstanceFatigue::finish`](crate::fatigue::record::InstanceFatigue)
//! does: residues as half cycles (checked to be residues), waiting planet sun-flank peaks as
//! half cycles, the worst flank per column, lives.
//!
//! Device buffers per chunk: `stacks` (the residue stacks of every signal, four levels per
//! u32), `fatigue` ([`FatigueAcc`] per instance), `flank_damage` (Miner sums per flank,
//! [`ChunkFatigue::flank_stride`] per instance), `histogram` (u32 half cycles of the rainflow
//! cells per signal, then engagement counts per flank and level, summed over the chunk),
//! `cell_damage` (the shafts' damage per full cycle and cell).

use super::error::GpuError;
use super::layout::*;
use crate::fatigue::flanks::{StageTeeth, ToothDamage, ToothGroup, ToothSpectra};
use crate::fatigue::histogram::CycleHistogram;
use crate::fatigue::levels::Levels as CpuLevels;
use crate::fatigue::rainflow::{Rainflow, SignalCycles};
use crate::fatigue::record::{FatigueConfig, FatigueRecord, InstanceSpectra, ShaftDamage, Signal};
use crate::fatigue::sn::{MinerRule, SnCurve as CpuSnCurve};
use crate::model::mesh::MAX_PAIRS;
use crate::stats::window::Window as CpuWindow;

/// What fatigue counts in one chunk: the configuration, the stage's teeth and the window.
#[derive(Debug, Clone, Copy)]
pub struct ChunkFatigue {
    config: FatigueConfig,
    teeth: StageTeeth,
    /// Fatigue window, state indices.
    n_from: u32,
    n_to: u32,
    /// Window length, s.
    window_s: f64,
}

/// A signal's levels as the WGSL quantiser takes them.
pub fn gpu_levels(l: &CpuLevels) -> Levels {
    let (lo, inv_w) = l.f32_constants();
    Levels {
        lo,
        inv_w,
        count: l.count(),
        pad: 0,
    }
}

fn sn_curve(c: &CpuSnCurve) -> SnCurve {
    SnCurve {
        k: c.k as f32,
        n_knee: c.n_knee as f32,
        limit: c.limit as f32,
        miner: match c.miner {
            MinerRule::Original => MINER_ORIGINAL,
            MinerRule::Elementary => MINER_ELEMENTARY,
            MinerRule::Haibach => MINER_HAIBACH,
        },
    }
}

/// Rainflow cells of a signal on `levels` levels, `L(L − 1)/2` (the triangle of
/// `CycleHistogram`).
pub fn cells(levels: u32) -> usize {
    let l = levels as usize;
    l * (l - 1) / 2
}

/// Words of one residue stack on `levels` levels: `2L` levels, four per word.
pub fn stack_words(levels: u32) -> usize {
    (2 * levels as usize).div_ceil(4)
}

/// The first `len` levels of a residue stack as the shaders pack it, four to a word, the
/// first in the lowest byte.
pub fn residue_points(words: &[u32], len: u32) -> Vec<u8> {
    (0..len as usize)
        .map(|k| (words[k / 4] >> (8 * (k % 4))) as u8)
        .collect()
}

impl ChunkFatigue {
    /// Counts over the states `n_from ..= n_to` of `window` of a stage with `teeth`, at step
    /// `dt` (s).
    pub fn new(config: FatigueConfig, teeth: StageTeeth, window: CpuWindow, dt: f64) -> Result<Self, GpuError> {
        let index = |n: i64| u32::try_from(n).map_err(|_| GpuError::OutOfRange(format!("the fatigue window ({n})")));
        Ok(ChunkFatigue {
            config,
            teeth,
            n_from: index(window.n_from)?,
            n_to: index(window.n_to)?,
            window_s: window.seconds(dt),
        })
    }

    /// Bytes per instance of the residue stacks and of the flank Miner sums, in precision `R`.
    pub fn instance_bytes<R: GpuReal>(config: FatigueConfig, teeth: StageTeeth) -> [usize; 2] {
        let f = ChunkFatigue {
            config,
            teeth,
            n_from: 0,
            n_to: 0,
            window_s: 0.0,
        };
        [4 * f.stack_words_per_instance(), size_of::<R>() * f.flank_stride()]
    }

    /// Levels L of every signal.
    pub fn levels(&self) -> u32 {
        self.config.mesh.count()
    }

    /// `2N + 2` signals.
    pub fn signals(&self) -> usize {
        2 * self.teeth.planets as usize + 2
    }

    fn cells(&self) -> usize {
        cells(self.levels())
    }

    fn stack_words(&self) -> usize {
        stack_words(self.levels())
    }

    /// Residue stack words of one instance.
    pub fn stack_words_per_instance(&self) -> usize {
        self.signals() * self.stack_words()
    }

    /// All flanks of the four groups: `zs + 2N·zp + zr`.
    fn flanks(&self) -> usize {
        ToothGroup::ALL.iter().map(|&g| self.teeth.flanks(g)).sum()
    }

    /// Entries of `flank_damage` per instance: bending (zs, N·zp, zr), contact (all flanks),
    /// waiting sun-flank peaks (N·zp); 0 without tooth damage.
    pub fn flank_stride(&self) -> usize {
        let t = &self.teeth;
        match self.config.tooth {
            Some(_) => (2 * t.zs + 2 * t.zr + 4 * t.planets * t.zp) as usize,
            None => 0,
        }
    }

    /// Entries of the chunk histogram: the signals' cells, then a row of L per flank.
    pub fn histogram_len(&self) -> usize {
        self.signals() * self.cells() + self.flanks() * self.levels() as usize
    }

    /// The control uniform.
    pub fn control(&self) -> FatigueControl {
        let c = &self.config;
        let sn = c.tooth.map_or(ToothSn::default(), |t| ToothSn {
            c_f: t.c_f as f32,
            c_h: t.c_h as f32,
            pad0: 0,
            pad1: 0,
            bending: sn_curve(&t.bending),
            contact: sn_curve(&t.contact),
        });
        FatigueControl {
            mesh: gpu_levels(&c.mesh),
            sun_shaft: gpu_levels(&c.sun_shaft),
            drum_shaft: gpu_levels(&c.drum_shaft),
            teeth: ToothControl {
                sn,
                levels: gpu_levels(&c.mesh),
                hist_base: (self.signals() * self.cells()) as u32,
                stride: self.flank_stride() as u32,
                damage: c.tooth.is_some() as u32,
                pad: 0,
            },
            signals: self.signals() as u32,
            stack_words: self.stack_words() as u32,
            cells: self.cells() as u32,
            shaft_damage: c.shafts.is_some() as u32,
            n_from: self.n_from,
            n_to: self.n_to,
            pad0: 0,
            pad1: 0,
        }
    }

    /// Initial Miner sums of `count` instances: zeros, and no sun-flank peak waiting (−1).
    pub fn initial_flanks<R: GpuReal>(&self, count: usize) -> Vec<R> {
        let stride = self.flank_stride();
        if stride == 0 {
            return Vec::new();
        }
        let pending = stride - (self.teeth.planets * self.teeth.zp) as usize;
        let one: Vec<R> = (0..stride)
            .map(|k| if k >= pending { -R::one() } else { R::zero() })
            .collect();
        one.repeat(count)
    }

    /// Damage of one full cycle per cell of the sun shaft, then of the drum shaft (empty
    /// without shaft damage): `ShaftSn::cycle_damage` at the cell's range and mean.
    pub fn cell_damage<R: GpuReal>(&self) -> Vec<R> {
        let Some(shafts) = self.config.shafts else {
            return Vec::new();
        };
        let l = self.levels();
        let mut out = Vec::with_capacity(2 * self.cells());
        for (sn, lv) in [
            (shafts.sun, self.config.sun_shaft),
            (shafts.drum, self.config.drum_shaft),
        ] {
            for hi in 1..l {
                for lo in 0..hi {
                    let (range, mean) = (lv.range_of(hi - lo), lv.mean_of(hi + lo));
                    out.push(R::of(sn.cycle_damage(range, mean)));
                }
            }
        }
        out
    }

    /// The most one histogram cell can grow per instance in a dispatch of `steps` steps: a
    /// rainflow cell by two halves per closed cycle, at most `2L + steps` (each cycle
    /// removes two points, which were on the stack or pushed in this dispatch); a flank row
    /// by one per engagement that ends, at most `MAX_PAIRS` per mesh and state, a sun tooth
    /// meeting every planet.
    pub fn cell_growth_per_dispatch(&self, steps: u32) -> u64 {
        let states = u64::from(steps) + 1;
        let rainflow = 2 * u64::from(self.levels()) + states;
        let engagements = MAX_PAIRS as u64 * u64::from(self.teeth.planets) * states;
        rainflow.max(engagements)
    }

    /// The chunk's spectra from its histogram (u64 sums of the u32 read-backs): the cycles
    /// closed on the device, before the residues are added.
    pub fn pooled(&self, histogram: &[u64]) -> InstanceSpectra {
        let cells = self.cells();
        let c = &self.config;
        let signals = Signal::all(self.teeth.planets)
            .into_iter()
            .enumerate()
            .map(|(s, signal)| {
                let lv = match signal {
                    Signal::SunShaft => c.sun_shaft,
                    Signal::DrumShaft => c.drum_shaft,
                    _ => c.mesh,
                };
                let halves = histogram[s * cells..(s + 1) * cells].to_vec();
                let cycles = SignalCycles {
                    levels: lv,
                    hist: CycleHistogram::from_halves(lv.count(), halves),
                    clamped: 0,
                };
                (signal, cycles)
            })
            .collect();
        let l = self.levels() as usize;
        let mut at = self.signals() * cells;
        let counts = ToothGroup::ALL.map(|g| {
            let len = self.teeth.flanks(g) * l;
            at += len;
            histogram[at - len..at].to_vec()
        });
        InstanceSpectra {
            signals,
            teeth: ToothSpectra::from_counts(c.mesh, self.teeth, counts, [0; 4]),
        }
    }

    /// Ends the window of one completed instance from its read-back state (`stacks`: its
    /// residue words; `flanks`: its Miner sums), adding its residue half cycles and its clamp
    /// counts into the chunk's `pooled` spectra. A stored residue that no count can leave
    /// behind is a device fault ([`GpuError::Residue`]).
    pub fn finish<R: GpuReal>(
        &self,
        instance: u64,
        acc: &FatigueAcc<R>,
        stacks: &[u32],
        flanks: &[R],
        pooled: &mut InstanceSpectra,
    ) -> Result<FatigueRecord, GpuError> {
        let words = self.stack_words();
        let mut shaft = [acc.shaft_damage[0].f64(), acc.shaft_damage[1].f64()];
        let mut clamped = Vec::with_capacity(self.signals() + 4);
        for (s, (signal, cycles)) in pooled.signals.iter_mut().enumerate() {
            let signal = *signal;
            let points = residue_points(&stacks[s * words..(s + 1) * words], acc.residue_len[s]);
            let residue = Rainflow::from_residue(&points).map_err(|e| GpuError::Residue {
                instance,
                signal: signal.name(),
                message: e.to_string(),
            })?;
            let mut halves = CycleHistogram::new(cycles.levels.count());
            residue.finish(&mut halves);
            let shaft_sn = match (signal, self.config.shafts) {
                (Signal::SunShaft, Some(sh)) => Some((0, sh.sun)),
                (Signal::DrumShaft, Some(sh)) => Some((1, sh.drum)),
                _ => None,
            };
            if let Some((k, sn)) = shaft_sn {
                shaft[k] += sn.damage(&halves, &cycles.levels);
            }
            cycles.hist.merge(&halves);
            cycles.clamped += u64::from(acc.clamped[s]);
            clamped.push((signal.clamped_name(), u64::from(acc.clamped[s])));
        }
        for g in ToothGroup::ALL {
            clamped.push((g.clamped_name(), u64::from(acc.tooth_clamped[g as usize])));
        }
        let tooth_damage = self
            .config
            .tooth
            .map(|sn| self.tooth_damage(sn, flanks).finish(self.teeth));
        Ok(FatigueRecord {
            window_s: self.window_s,
            clamped,
            spectra: None,
            tooth_damage,
            shaft_damage: self.config.shafts.map(|_| ShaftDamage {
                sun: shaft[0],
                drum: shaft[1],
            }),
        })
    }

    /// An instance's flank sums in the layout `shaders/fatigue/flanks.wgsl` documents.
    fn tooth_damage<R: GpuReal>(&self, sn: crate::fatigue::sn::ToothSn, flanks: &[R]) -> ToothDamage {
        let t = &self.teeth;
        let (zs, zr, np) = (t.zs as usize, t.zr as usize, (t.planets * t.zp) as usize);
        let mut at = 0;
        let mut take = |len: usize| {
            at += len;
            flanks[at - len..at].iter().map(|v| v.f64()).collect::<Vec<f64>>()
        };
        let bending_sun = take(zs);
        let bending_planet = take(np);
        let bending_ring = take(zr);
        let contact = [take(zs), take(np), take(np), take(zr)];
        let pending_sun = take(np).into_iter().map(|v| (v >= 0.0).then_some(v)).collect();
        ToothDamage {
            sn,
            bending_sun,
            bending_planet,
            bending_ring,
            contact,
            pending_sun,
        }
    }
}
