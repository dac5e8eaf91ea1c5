//! The WGSL source: the files of `shaders/`, each the twin of a Rust file of the CPU
//! reference, concatenated in dependency order into one module, in f32 or (with `alias real`
//! swapped) in f64; its hash for output metadata; naga validation.

/// The shader files in the order they are concatenated: each uses only what comes before.
pub const SHADER_FILES: [(&str, &str); 16] = [
    ("real.wgsl", include_str!("../../../shaders/real.wgsl")),
    ("params.wgsl", include_str!("../../../shaders/params.wgsl")),
    ("state.wgsl", include_str!("../../../shaders/state.wgsl")),
    ("motor.wgsl", include_str!("../../../shaders/motor.wgsl")),
    ("mesh.wgsl", include_str!("../../../shaders/mesh.wgsl")),
    ("load.wgsl", include_str!("../../../shaders/load.wgsl")),
    ("rhs.wgsl", include_str!("../../../shaders/rhs.wgsl")),
    ("observe.wgsl", include_str!("../../../shaders/observe.wgsl")),
    ("instance.wgsl", include_str!("../../../shaders/instance.wgsl")),
    ("levels.wgsl", include_str!("../../../shaders/levels.wgsl")),
    ("rainflow.wgsl", include_str!("../../../shaders/rainflow.wgsl")),
    ("engagement.wgsl", include_str!("../../../shaders/engagement.wgsl")),
    ("sn.wgsl", include_str!("../../../shaders/sn.wgsl")),
    ("teeth.wgsl", include_str!("../../../shaders/teeth.wgsl")),
    ("fatigue.wgsl", include_str!("../../../shaders/fatigue.wgsl")),
    ("step.wgsl", include_str!("../../../shaders/step.wgsl")),
];

/// The compute entry point (`shaders/step.wgsl`).
pub const ENTRY_POINT: &str = "advance";

/// The pipeline constant that switches the fatigue counts on (`override FATIGUE` in
/// `shaders/step.wgsl`; 0 or 1).
pub const FATIGUE_CONSTANT: &str = "FATIGUE";

/// The rainflow test kernel's module: the precision, the quantiser, the rainflow counter and
/// the kernel (`shaders/rainflow_signal.wgsl`), in f32.
pub const SIGNAL_FILES: [(&str, &str); 4] = [
    ("real.wgsl", include_str!("../../../shaders/real.wgsl")),
    ("levels.wgsl", include_str!("../../../shaders/levels.wgsl")),
    ("rainflow.wgsl", include_str!("../../../shaders/rainflow.wgsl")),
    (
        "rainflow_signal.wgsl",
        include_str!("../../../shaders/rainflow_signal.wgsl"),
    ),
];

/// The rainflow test kernel's entry point.
pub const SIGNAL_ENTRY_POINT: &str = "count_signal";

/// The rainflow test kernel's module, in f32.
pub fn signal_source() -> String {
    SIGNAL_FILES
        .iter()
        .map(|(name, text)| format!("// ---- shaders/{name} ----\n{text}\n"))
        .collect()
}

pub use crate::integration::Precision;

const ALIAS_F32: &str = "alias real = f32;";
const ALIAS_F64: &str = "alias real = f64;";

/// The first `files` shader files of [`SHADER_FILES`] concatenated, in `precision`.
pub fn assembled_prefix(precision: Precision, files: usize) -> String {
    let mut out = String::new();
    for (name, text) in &SHADER_FILES[..files] {
        out.push_str(&format!("// ---- shaders/{name} ----\n"));
        out.push_str(text);
        out.push('\n');
    }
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
