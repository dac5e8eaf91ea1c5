//! Study batches on the GPU: the instances of a batch gathered into chunks whose tooth
//! tables, pulses and fatigue buffers fit the device, one invocation per instance,
//! parameters uploaded once per chunk, statistics read back at the end of the window.

use super::buffers::{control, dispatches};
use super::error::GpuError;
use super::fatigue::ChunkFatigue;
use super::layout::*;
use super::pack::{pack, stat_record, Packed};
use super::runner::{fate, to_u32, GpuStudyRunner};
use crate::fatigue::flanks::StageTeeth;
use crate::integration::{Batch, InstanceInputs, InstanceResult, Integration, PooledSpectra, Precision};
use crate::model::params::Params;
use crate::stats::window::Window as CpuWindow;

/// An instance waiting in a group: its index in the inputs, its static mesh force, its packing.
struct Member<R: GpuReal> {
    index: usize,
    static_force: f64,
    packed: Packed<R>,
}

/// The instances of one chunk being gathered, the tooth-table and pulse entries they use, and
/// their stage's teeth (one per group: the fatigue buffers are laid out by them).
struct Group<R: GpuReal> {
    members: Vec<Member<R>>,
    teeth: usize,
    pulses: usize,
    stage: Option<StageTeeth>,
}

impl<R: GpuReal> Default for Group<R> {
    fn default() -> Self {
        Group {
            members: Vec::new(),
            teeth: 0,
            pulses: 0,
            stage: None,
        }
    }
}

/// A chunk's fatigue state read back after its last dispatch.
struct FatigueReadback<R: GpuReal> {
    accs: Vec<FatigueAcc<R>>,
    stacks: Vec<u32>,
    flanks: Vec<R>,
    /// The chunk histogram, summed over every read-back.
    histogram: Vec<u64>,
}

/// What running a chunk to the end of its window left on the device.
struct Executed<R: GpuReal> {
    states: Vec<InstanceState<R>>,
    accumulators: Vec<Accumulator<R>>,
    fatigue: Option<FatigueReadback<R>>,
}

impl GpuStudyRunner {
    /// Integrates `inputs` (any instances of a study, in order) as `how` says; results in the
    /// same order. An instance without the loaded steady state it needs gets
    /// [`crate::integration::Fate::NoSteadyState`] without running. With fatigue, the records
    /// carry no spectra of their own: [`Batch::spectra`] holds each device group's sums.
    pub fn run_chunk(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, GpuError> {
        match self.precision {
            Precision::F32 => self.run_chunk_in::<f32>(inputs, how),
            Precision::F64 => self.run_chunk_in::<f64>(inputs, how),
        }
    }

    fn run_chunk_in<R: GpuReal>(&self, inputs: &[InstanceInputs], how: &Integration) -> Result<Batch, GpuError> {
        let limits = self.device.limits();
        let max_binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let fits = |entries: usize, item: usize| (entries * item) as u64 <= max_binding;
        let chunk = self.max_chunk();
        let mut out = Batch {
            results: Vec::new(),
            spectra: Vec::new(),
        };
        let mut results: Vec<Option<InstanceResult>> = vec![None; inputs.len()];
        let mut group = Group::default();
        for (k, input) in inputs.iter().enumerate() {
            let params = how.params(input);
            let static_force = params.static_mesh_force();
            if how.lacks_steady_state(&params) {
                results[k] = Some(InstanceResult::no_steady_state(&params, how));
                continue;
            }
            let teeth = tooth_count(&params);
            let pulses = params.load.pulses.len();
            let stage = StageTeeth::new(&params.design.planetary);
            let fatigue_fits = |members: usize| {
                how.fatigue.is_none_or(|c| {
                    ChunkFatigue::instance_bytes::<R>(c, stage)
                        .iter()
                        .all(|&bytes| fits(members, bytes))
                })
            };
            if !group.members.is_empty()
                && (group.members.len() == chunk
                    || (how.fatigue.is_some() && group.stage != Some(stage))
                    || !fits(group.teeth + teeth, size_of::<ToothError<R>>())
                    || !fits(group.pulses + pulses, size_of::<Pulse<R>>())
                    || !fatigue_fits(group.members.len() + 1))
            {
                self.finish_group(inputs, how, &mut group, &mut results, &mut out.spectra)?;
            }
            let initial = how.initial(&params);
            let mut packed = pack::<R>(&params, &initial, how.max_compression, group.teeth, group.pulses)?;
            packed.bounds.fatigue_levels = how.fatigue.map_or(0, |c| c.mesh.count() as u64);
            group.teeth += teeth;
            group.pulses += pulses;
            group.stage = Some(stage);
            group.members.push(Member {
                index: k,
                static_force,
                packed,
            });
        }
        if !group.members.is_empty() {
            self.finish_group(inputs, how, &mut group, &mut results, &mut out.spectra)?;
        }
        out.results = results
            .into_iter()
            .map(|r| r.expect("every instance has a result"))
            .collect();
        Ok(out)
    }

    /// Runs the instances of `group` to the end of the window, stores their results (and,
    /// with fatigue, the group's spectra) and empties the group. The device sums the spectra
    /// over the whole group; as on the CPU, only completed and stalled instances may count,
    /// so a group in which some instance diverged is run once more without it (the others'
    /// results are bitwise the same alone, see the module documentation).
    fn finish_group<R: GpuReal>(
        &self,
        inputs: &[InstanceInputs],
        how: &Integration,
        group: &mut Group<R>,
        results: &mut [Option<InstanceResult>],
        spectra: &mut Vec<PooledSpectra>,
    ) -> Result<(), GpuError> {
        let packed: Vec<&Packed<R>> = group.members.iter().map(|m| &m.packed).collect();
        let n_to = to_u32(how.window.n_to, "the window's end")?;
        let stage = group.stage.expect("a group has members");
        let fatigue = how
            .fatigue
            .map(|c| ChunkFatigue::new(c, stage, how.window, how.dt))
            .transpose()?;
        let mut run = self.execute(&packed, &packed, &how.window, fatigue.as_ref())?;
        let mut completed = Vec::new();
        for (k, (m, st)) in group.members.iter().zip(&run.states).enumerate() {
            let fate = fate(st, n_to, inputs[m.index].instance)?;
            if fate.has_statistics() {
                completed.push(k);
            }
            results[m.index] = Some(InstanceResult {
                fate,
                stats: Some(stat_record(
                    &run.accumulators[k],
                    &m.packed.params.reference,
                    st.limited_steps,
                )),
                static_force: m.static_force,
                dt: how.dt,
                fatigue: None,
                reason: None,
            });
        }
        if let (Some(f), false) = (&fatigue, completed.is_empty()) {
            let readback = if completed.len() < packed.len() {
                let survivors: Vec<&Packed<R>> = completed.iter().map(|&k| packed[k]).collect();
                let rerun = self.execute(&packed, &survivors, &how.window, Some(f))?;
                for (&k, st) in completed.iter().zip(&rerun.states) {
                    let m = &group.members[k];
                    let (instance, before) = (inputs[m.index].instance, results[m.index].as_ref().map(|r| r.fate));
                    if Some(fate(st, n_to, instance)?) != before {
                        return Err(GpuError::Validation(format!(
                            "instance {instance} ended differently on the rerun without the diverged"
                        )));
                    }
                }
                rerun.fatigue
            } else {
                run.fatigue.take()
            };
            let readback = readback.expect("fatigue was asked for");
            let mut pooled = f.pooled(&readback.histogram);
            let (words, stride) = (f.stack_words_per_instance(), f.flank_stride());
            for (pos, &k) in completed.iter().enumerate() {
                let m = &group.members[k];
                let record = f.finish(
                    inputs[m.index].instance,
                    &readback.accs[pos],
                    &readback.stacks[pos * words..(pos + 1) * words],
                    &readback.flanks[pos * stride..(pos + 1) * stride],
                    &mut pooled,
                )?;
                results[m.index].as_mut().expect("stored above").fatigue = Some(record);
            }
            spectra.push(PooledSpectra {
                instances: completed.len() as u64,
                spectra: pooled,
            });
        }
        *group = Group::default();
        Ok(())
    }

    /// Runs `members` (whose tooth tables and pulses are in those of `tables`) from state 0 to
    /// the end of `window`, with fatigue counts when given, and reads back what they left.
    fn execute<R: GpuReal>(
        &self,
        tables: &[&Packed<R>],
        members: &[&Packed<R>],
        window: &CpuWindow,
        fatigue: Option<&ChunkFatigue>,
    ) -> Result<Executed<R>, GpuError> {
        let n_to = to_u32(window.n_to, "the window's end")?;
        let chunk = self.upload(tables, members, 0, fatigue)?;
        let steps = self.steps_per_dispatch(members);
        let control = control(&chunk, window, steps, n_to, 0, 0, 0)?;
        let mut histogram = fatigue.map(|f| vec![0u64; f.histogram_len()]);
        self.advance_counting(
            &chunk,
            &control,
            dispatches(0, n_to, steps),
            fatigue,
            histogram.as_mut(),
        )?;
        let fatigue = match (fatigue, histogram) {
            (Some(f), Some(histogram)) => Some(FatigueReadback {
                accs: self.read(&chunk.fatigue)?,
                stacks: self.read(&chunk.stacks)?,
                flanks: if f.flank_stride() > 0 {
                    self.read(&chunk.flank_damage)?
                } else {
                    Vec::new()
                },
                histogram,
            }),
            _ => None,
        };
        Ok(Executed {
            states: self.read(&chunk.states)?,
            accumulators: self.read(&chunk.accumulators)?,
            fatigue,
        })
    }
}

/// Entries of an instance's tooth tables (`InstanceParams::teeth_base`).
fn tooth_count(p: &Params<f64>) -> usize {
    let t = &p.teeth;
    t.sun.len() + t.ring.len() + t.planet_sun.iter().chain(&t.planet_ring).map(Vec::len).sum::<usize>()
}
