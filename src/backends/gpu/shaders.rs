//! The WGSL source: the files of `shaders/`, each the twin of a Rust file of the CPU
//! reference at the mirrored path (`shaders/model/rhs.wgsl` ↔ `src/model/rhs.rs`,
//! `shaders/backends/` ↔ `src/backends/cpu/`), concatenated in dependency order into one
//! module, in f32 or (with `alias real` swapped) in f64; its hash for output metadata; naga
//! validation.

/// A shader file of the table: its path under `shaders/` (mirroring its CPU twin's path
/// under `src/`) and its text.
macro_rules! shader {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../shaders/", $path)))
    };
}

/// The shader files in the order they are concatenated: each uses only what comes before.
pub const SHADER_FILES: [(&str, &str); 17] = [
    shader!("model/real.wgsl"),
    shader!("model/params.wgsl"),
    shader!("model/state.wgsl"),
    shader!("model/motor.wgsl"),
    shader!("model/mesh.wgsl"),
    shader!("model/load.wgsl"),
    shader!("model/rhs.wgsl"),
    shader!("model/observe.wgsl"),
    shader!("stats/window.wgsl"),
    shader!("fatigue/levels.wgsl"),
    shader!("fatigue/rainflow.wgsl"),
    shader!("fatigue/engagement.wgsl"),
    shader!("fatigue/sn.wgsl"),
    shader!("fatigue/flanks.wgsl"),
    shader!("fatigue/record.wgsl"),
    shader!("backends/step.wgsl"),
    shader!("backends/run.wgsl"),
];

/// The compute entry point (`shaders/backends/run.wgsl`).
pub const ENTRY_POINT: &str = "advance";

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

/// The rainflow test kernel's module, in f32.
pub fn signal_source() -> String {
    SIGNAL_FILES
        .iter()
        .map(|(path, text)| format!("// ---- shaders/{path} ----\n{text}\n"))
        .collect()
}

/// The precision the shaders run in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    F32,
    /// Needs the adapter's `SHADER_F64`.
    F64,
}

const ALIAS_F32: &str = "alias real = f32;";
const ALIAS_F64: &str = "alias real = f64;";

/// The first `files` shader files of [`SHADER_FILES`] concatenated, in `precision`.
pub fn assembled_prefix(precision: Precision, files: usize) -> String {
    let mut out = String::new();
    for (path, text) in &SHADER_FILES[..files] {
        out.push_str(&format!("// ---- shaders/{path} ----\n"));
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
