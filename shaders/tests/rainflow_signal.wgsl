// CPU twin: src/fatigue/rainflow.rs (`RainflowCounter::record`) over stored f32 samples: a
// test kernel, assembled after model/real.wgsl, fatigue/levels.wgsl and fatigue/rainflow.wgsl
// into a module of its own (`shaders::signal_source`). One invocation per signal quantises
// and counts the samples `first .. first + count` of its signal, resuming from the residue
// the previous dispatch left; the host ends the count (`Rainflow::finish`). `tests/gpu.rs`
// feeds the same samples to the CPU twin and expects identical levels, histograms and clamp
// counts.

/// One dispatch of the test kernel.
struct SignalControl {
    levels: Levels,
    signals: u32,
    // Samples per signal.
    length: u32,
    // The samples of this dispatch: `first .. first + count`.
    first: u32,
    count: u32,
    // Words of one residue stack and cells of one histogram.
    stack_words: u32,
    cells: u32,
    pad0: u32,
    pad1: u32,
}

/// Signal s, sample k at `s·length + k`.
@group(0) @binding(0) var<storage, read> samples: array<f32>;
/// The level of every sample, as `samples`.
@group(0) @binding(1) var<storage, read_write> sample_levels: array<u32>;
/// Per signal: residue length, clamped samples.
@group(0) @binding(2) var<storage, read_write> signal_state: array<vec2<u32>>;
@group(0) @binding(3) var<uniform> signal_control: SignalControl;

@compute @workgroup_size(WORKGROUP_SIZE)
fn count_signal(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = id.x;
    let c = signal_control;
    if (s >= c.signals) {
        return;
    }
    var state = signal_state[s];
    let end = min(c.first + c.count, c.length);
    for (var k = c.first; k < end; k++) {
        let at = s * c.length + k;
        let q = quantise(c.levels, samples[at]);
        sample_levels[at] = q.level;
        state.y += q.clamped;
        state.x = rainflow_push(s * c.stack_words, state.x, q.level, s * c.cells, NO_TABLE).len;
    }
    signal_state[s] = state;
}
