// CPU twin: src/fatigue/rainflow.rs (and the cell layout of src/fatigue/histogram.rs) —
// streaming four-point rainflow counting on a level sequence, ASTM E1049-85 §5.4.4 (issue:
// fatigue spectra, items 1 and 5). The rules, step by step, are those of `Rainflow::push`:
//
// 1. a level equal to the last point merges with it;
// 2. with two or more points, a level continuing the last excursion replaces the last point,
//    otherwise it is pushed;
// 3. while four or more points `s1 s2 s3 s4` are on top and the inner range `|s2 − s3|` is at
//    most both outer ranges, one full cycle `s2–s3` is counted and `s2`, `s3` are removed.
//
// The residue left behind rises, then falls, strictly in its ranges (one tie at the top), so
// on L levels it never holds more than 2L − 1 points; one more is pushed before rule 3 runs:
// a stack of 2L slots, four 8-bit levels per u32 word, `L/2` words per signal. The residue is
// all the state there is, so a count resumes across dispatches from the stored stack and
// its length; the host counts what is left at the end as half cycles (`Rainflow::finish`).
//
// Closed cycles go to the chunk's histogram with u32 `atomicAdd`, two half cycles each, in
// the triangle layout `b(b − 1)/2 + a` (a < b) of `CycleHistogram`; the host adds it into u64
// after every block of dispatches small enough that no cell can pass 2³².

/// No damage table (`Pushed::damage` stays 0).
const NO_TABLE: u32 = 0xffffffffu;

/// Residue stacks of every signal of every instance of the chunk.
@group(0) @binding(8) var<storage, read_write> stacks: array<u32>;
/// Half-cycle counts of the chunk: rainflow cells per signal, then tooth engagements.
@group(0) @binding(11) var<storage, read_write> histogram: array<atomic<u32>>;
/// Damage of one full cycle per cell, for the signals that have S–N data (the shafts);
/// `ShaftSn::cycle_damage` at the cell's range and mean, computed on the host.
@group(0) @binding(12) var<storage, read> cell_damage: array<real>;

/// Triangle index of the cell between levels `a ≠ b`; `histogram::index`.
fn cell_index(a: u32, b: u32) -> u32 {
    let lo = min(a, b);
    let hi = max(a, b);
    return hi * (hi - 1u) / 2u + lo;
}

/// Point `k` of the residue stack starting at word `base`.
fn residue_at(base: u32, k: u32) -> u32 {
    return (stacks[base + (k >> 2u)] >> ((k & 3u) * 8u)) & 0xffu;
}

/// Sets point `k` of the residue stack starting at word `base` to level `v < 256`.
fn residue_put(base: u32, k: u32, v: u32) {
    let word = base + (k >> 2u);
    let shift = (k & 3u) * 8u;
    stacks[word] = (stacks[word] & ~(0xffu << shift)) | (v << shift);
}

/// `|a − b|`.
fn level_range(a: u32, b: u32) -> u32 {
    return max(a, b) - min(a, b);
}

/// A residue's new length and the damage of the cycles the push closed.
struct Pushed {
    len: u32,
    damage: real,
}

/// Takes level `q` into the residue of `len` points at word `base`, counting closed cycles
/// into the histogram cells from `hist_base` and their damage from `cell_damage[table ..]`
/// (`NO_TABLE`: none); `Rainflow::push`. Loop passes: the cycles closed, plus one.
fn rainflow_push(base: u32, len_in: u32, q: u32, hist_base: u32, table: u32) -> Pushed {
    var len = len_in;
    var damage = real(0);
    if (len == 0u) {
        residue_put(base, 0u, q);
        return Pushed(1u, damage);
    }
    let last = residue_at(base, len - 1u);
    if (last == q) {
        return Pushed(len, damage);
    }
    if (len >= 2u && (last > residue_at(base, len - 2u)) == (q > last)) {
        residue_put(base, len - 1u, q);
    } else {
        residue_put(base, len, q);
        len += 1u;
    }
    loop {
        if (len < 4u) {
            break;
        }
        let s1 = residue_at(base, len - 4u);
        let s2 = residue_at(base, len - 3u);
        let s3 = residue_at(base, len - 2u);
        let s4 = residue_at(base, len - 1u);
        let inner = level_range(s2, s3);
        if (inner > level_range(s1, s2) || inner > level_range(s3, s4)) {
            break;
        }
        let cell = cell_index(s2, s3);
        atomicAdd(&histogram[hist_base + cell], 2u);
        if (table != NO_TABLE) {
            damage += cell_damage[table + cell];
        }
        residue_put(base, len - 3u, s4);
        len -= 2u;
    }
    return Pushed(len, damage);
}
