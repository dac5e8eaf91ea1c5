//! The WGSL source: the files of `shaders/`, each the twin of a Rust file of the CPU
//! reference at the mirrored path (`shaders/model/rhs.wgsl` ↔ `src/model/rhs.rs`,
//! `shaders/backends/` ↔ `src/backends/cpu/`), concatenated in dependency order into one
//! module, in f32 or (with `alias real` swapped) in f64; its hash for output metadata; naga
//! validation.
//!
//! The constants the shaders share with Rust are not written in WGSL: [`SHARED_CONSTANTS`]
//! takes them from the Rust items and every assembled module begins with them as WGSL
//! (`// ---- generated from Rust: <file> ----`, then `const NAME: u32 = …u;`).

use super::layout::{
    DIVERGED, MAX_SIGNALS, MINER_ELEMENTARY, MINER_HAIBACH, MINER_ORIGINAL, MOTOR_CIRCUIT, MOTOR_DQ, MOTOR_KLOSS, NONE,
    RUNNING, SHORT, STALLED, WORKGROUP_SIZE,
};
use crate::backends::cpu::crest::CREST_ITERATIONS;
use crate::backends::cpu::step::{MAX_EVENT_SPLITS, ROOT_ITERATIONS};
use crate::fatigue::flanks::ToothGroup;
use crate::fatigue::levels::MAX_LEVELS;
use crate::model::mesh::MAX_PAIRS;
use crate::model::planetary::MAX_PLANETS;
use crate::model::state::{Layout, MAX_DIM, OMEGA_C, PHI, Q0, QD, QM, QP, QR, QS};

/// A Rust constant as the shaders see it: a WGSL `u32` named `name`, and the Rust expression
/// it is generated from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SharedConstant {
    pub name: &'static str,
    pub value: u32,
    pub rust: &'static str,
}

/// `x` as a WGSL `u32` (a compile error where it does not fit).
const fn wgsl_u32(x: u64) -> u32 {
    assert!(x <= u32::MAX as u64, "a shared constant does not fit a WGSL u32");
    x as u32
}

/// `shared!(NAME)`: the Rust constant `NAME` under its own name; `shared!(NAME = expr)`: the
/// value of `expr` as the WGSL constant `NAME`.
macro_rules! shared {
    ($name:ident) => {
        shared!($name = $name)
    };
    ($name:ident = $value:expr) => {
        SharedConstant {
            name: stringify!($name),
            value: wgsl_u32($value as u64),
            rust: stringify!($value),
        }
    };
}

/// The constants the shaders share with Rust, with the Rust file each comes from; each has
/// its one definition there. The shaders use them by these names (`MOTOR_DQ`, `NONE`, …) and
/// define none of them; the constants that exist only in WGSL stay in its files.
pub const SHARED_CONSTANTS: [(&str, &[SharedConstant]); 7] = [
    ("src/model/planetary.rs", &[shared!(MAX_PLANETS)]),
    (
        "src/model/state.rs",
        &[
            shared!(PHI),
            shared!(OMEGA_C),
            shared!(Q0),
            shared!(QM),
            shared!(QS),
            shared!(QR),
            shared!(QD),
            shared!(QP),
            shared!(NQ = Layout { planets: MAX_PLANETS }.nq()),
        ],
    ),
    ("src/model/mesh.rs", &[shared!(MAX_PAIRS)]),
    (
        "src/backends/cpu/step.rs",
        &[shared!(MAX_EVENT_SPLITS), shared!(ROOT_ITERATIONS)],
    ),
    ("src/backends/cpu/crest.rs", &[shared!(CREST_ITERATIONS)]),
    (
        "src/fatigue/flanks.rs",
        &[
            shared!(GROUP_SUN = ToothGroup::Sun),
            shared!(GROUP_PLANET_SUN = ToothGroup::PlanetSunFlank),
            shared!(GROUP_PLANET_RING = ToothGroup::PlanetRingFlank),
            shared!(GROUP_RING = ToothGroup::Ring),
            shared!(TOOTH_GROUPS = ToothGroup::ALL.len()),
        ],
    ),
    (
        "src/backends/gpu/layout.rs",
        &[
            shared!(MOTOR_CIRCUIT),
            shared!(MOTOR_KLOSS),
            shared!(MOTOR_DQ),
            shared!(RUNNING),
            shared!(DIVERGED),
            shared!(SHORT),
            shared!(STALLED),
            shared!(NONE),
            shared!(MINER_ORIGINAL),
            shared!(MINER_ELEMENTARY),
            shared!(MINER_HAIBACH),
            shared!(MAX_SIGNALS),
            shared!(WORKGROUP_SIZE),
        ],
    ),
];

// What the WGSL spells out for the present values of shared constants: the state as eight
// vec4s moved whole in model/rhs.wgsl (NQ = 12) and eight mesh forces per row in
// model/observe.wgsl; the pairs of a mesh as the lanes of a vec4 and the bits of a 4-bit mask
// (model/mesh.wgsl, fatigue/engagement.wgsl); residue points as bytes (fatigue/rainflow.wgsl);
// the tooth groups indexed by `ToothGroup as u32` on the host and in `ToothGroup::ALL` order
// in fatigue/flanks.wgsl.
const _: () = assert!(
    MAX_PLANETS == 8 && MAX_DIM <= 32,
    "the WGSL state is written for 8 planets"
);
const _: () = assert!(MAX_PAIRS == 4, "the WGSL meshes hold their pairs in a vec4");
const _: () = assert!(
    CREST_ITERATIONS == 0,
    "the WGSL dense output (backends/crest.wgsl) probes each bracket once"
);
const _: () = assert!(MAX_LEVELS <= 256, "the WGSL residue stacks hold levels in bytes");
const _: () = {
    let mut i = 0;
    while i < ToothGroup::ALL.len() {
        assert!(
            ToothGroup::ALL[i] as usize == i,
            "ToothGroup::ALL is in declaration order"
        );
        i += 1;
    }
};

/// [`SHARED_CONSTANTS`] in WGSL: for each Rust file its marker, then `const NAME: u32 = …u;`
/// per constant (with the Rust expression where it is not the constant itself).
pub fn shared_constants_wgsl() -> String {
    let mut out = String::new();
    for (file, constants) in &SHARED_CONSTANTS {
        out.push_str(&format!("// ---- generated from Rust: {file} ----\n"));
        for c in *constants {
            out.push_str(&format!("const {}: u32 = {}u;", c.name, c.value));
            if c.rust != c.name {
                out.push_str(&format!(" // {}", c.rust));
            }
            out.push('\n');
        }
        out.push('\n');
    }
    out
}

/// A shader file of the table: its path under `shaders/` (mirroring its CPU twin's path
/// under `src/`) and its text.
macro_rules! shader {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../shaders/", $path)))
    };
}

/// The shader files in the order they are concatenated: each uses only what comes before.
pub const SHADER_FILES: [(&str, &str); 20] = [
    shader!("model/real.wgsl"),
    shader!("model/params.wgsl"),
    shader!("model/state.wgsl"),
    shader!("model/motor.wgsl"),
    shader!("model/mesh.wgsl"),
    shader!("model/load.wgsl"),
    shader!("model/rhs.wgsl"),
    shader!("model/branches.wgsl"),
    shader!("model/dense.wgsl"),
    shader!("model/observe.wgsl"),
    shader!("stats/window.wgsl"),
    shader!("fatigue/levels.wgsl"),
    shader!("fatigue/rainflow.wgsl"),
    shader!("fatigue/engagement.wgsl"),
    shader!("fatigue/sn.wgsl"),
    shader!("fatigue/flanks.wgsl"),
    shader!("fatigue/record.wgsl"),
    shader!("backends/crest.wgsl"),
    shader!("backends/step.wgsl"),
    shader!("backends/run.wgsl"),
];

/// The compute entry point (`shaders/backends/run.wgsl`).
pub const ENTRY_POINT: &str = "advance";

/// The buffers of the [`ENTRY_POINT`] module, in binding order: (binding in group 0, the WGSL
/// global bound there). The host binds one buffer per entry, in this order; a test holds the
/// table to the bindings of the assembled module.
pub const BINDINGS: [(u32, &str); 14] = [
    (0, "instances"),
    (1, "teeth"),
    (2, "pulses"),
    (3, "states"),
    (4, "accumulators"),
    (5, "control"),
    (6, "rows"),
    (7, "fatigue_control"),
    (8, "stacks"),
    (9, "fatigue"),
    (10, "flank_damage"),
    (11, "histogram"),
    (12, "cell_damage"),
    (13, "crests"),
];

/// The pipeline constant that switches the fatigue counts on (`override FATIGUE` in
/// `shaders/backends/run.wgsl`; 0 or 1).
pub const FATIGUE_CONSTANT: &str = "FATIGUE";

/// The rainflow test kernel's module: the precision, the quantiser, the rainflow counter and
/// the kernel (`shaders/tests/rainflow_signal.wgsl`), in f32.
pub const SIGNAL_FILES: [(&str, &str); 4] = [
    shader!("model/real.wgsl"),
    shader!("fatigue/levels.wgsl"),
    shader!("fatigue/rainflow.wgsl"),
    shader!("tests/rainflow_signal.wgsl"),
];

/// The rainflow test kernel's entry point.
pub const SIGNAL_ENTRY_POINT: &str = "count_signal";

/// The buffers of the rainflow test kernel's module, in the order `signal::count_signals`
/// binds them: (binding in group 0, the WGSL global bound there).
pub const SIGNAL_BINDINGS: [(u32, &str); 7] = [
    (0, "samples"),
    (1, "sample_levels"),
    (2, "signal_state"),
    (3, "signal_control"),
    (8, "stacks"),
    (11, "histogram"),
    (12, "cell_damage"),
];

/// The rainflow test kernel's module, in f32.
pub fn signal_source() -> String {
    assemble(&SIGNAL_FILES)
}

/// The shared constants, then `files`, each after its marker `// ---- shaders/<path> ----`.
fn assemble(files: &[(&str, &str)]) -> String {
    let mut out = shared_constants_wgsl();
    for (path, text) in files {
        out.push_str(&format!("// ---- shaders/{path} ----\n"));
        out.push_str(text);
        out.push('\n');
    }
    out
}

pub use crate::integration::Precision;

const ALIAS_F32: &str = "alias real = f32;";
const ALIAS_F64: &str = "alias real = f64;";

/// The shared constants and the first `files` shader files of [`SHADER_FILES`]
/// concatenated, in `precision`.
pub fn assembled_prefix(precision: Precision, files: usize) -> String {
    let out = assemble(&SHADER_FILES[..files]);
    match precision {
        Precision::F32 => out,
        Precision::F64 => out.replacen(ALIAS_F32, ALIAS_F64, 1),
    }
}

/// The assembled module in `precision`.
pub fn source(precision: Precision) -> String {
    assembled_prefix(precision, SHADER_FILES.len())
}

/// Hash of the assembled f32 source (the f64 source is derived from it), for output
/// metadata: 64-bit FNV-1a as 16 hex digits.
pub fn shader_hash() -> String {
    let hash = source(Precision::F32).bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// Parses and validates WGSL `text` with naga (the f64 capability for [`Precision::F64`]);
/// the error names the file and line.
pub fn validate(text: &str, precision: Precision) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(text).map_err(|e| e.emit_to_string(text))?;
    let caps = match precision {
        Precision::F32 => naga::valid::Capabilities::empty(),
        Precision::F64 => naga::valid::Capabilities::FLOAT64,
    };
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(&module)
        .map_err(|e| e.emit_to_string(text))?;
    Ok(module)
}
