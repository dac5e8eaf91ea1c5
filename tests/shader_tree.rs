//! The shader tree against the source tree and the host, no GPU needed: every file under
//! `shaders/` names its CPU twin on its first line (`// CPU twin: <path>`), at the mirrored
//! path (`shaders/X/name.wgsl` ↔ `src/X/name.rs`, `shaders/backends/` ↔ `src/backends/cpu/`;
//! the test kernels of `shaders/tests/` name the file and the function they mirror); no two
//! shaders share a name; every file is assembled; the constants shared with Rust are generated,
//! never written in WGSL; and the assembled modules have exactly the entry points and the
//! bindings the host names.

use drumdrive::backends::gpu::shaders::{
    shared_constants_wgsl, signal_source, source, validate, Precision, BINDINGS, ENTRY_POINT, SHADER_FILES,
    SHARED_CONSTANTS, SIGNAL_BINDINGS, SIGNAL_ENTRY_POINT, SIGNAL_FILES,
};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const TWIN: &str = "// CPU twin: ";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir`, as paths relative to `base` with `/` separators, sorted.
fn files_under(base: &Path, dir: &Path, out: &mut Vec<String>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files_under(base, &path, out);
        } else {
            let rel = path.strip_prefix(base).unwrap();
            out.push(
                rel.components()
                    .map(|c| c.as_os_str().to_str().unwrap())
                    .collect::<Vec<_>>()
                    .join("/"),
            );
        }
    }
}

/// The files of `shaders/`, relative to it.
fn shader_paths() -> Vec<String> {
    let base = root().join("shaders");
    let mut out = Vec::new();
    files_under(&base, &base, &mut out);
    assert!(!out.is_empty(), "no files under shaders/");
    out
}

/// The first line's twin: the path (relative to the crate) and the rest of the line.
fn twin(shader: &str) -> (String, String) {
    let text = std::fs::read_to_string(root().join("shaders").join(shader)).unwrap();
    let first = text.lines().next().unwrap_or("");
    let Some(rest) = first.strip_prefix(TWIN) else {
        panic!("shaders/{shader}: the first line is not `{TWIN}<path> …`: {first:?}");
    };
    let (path, rest) = rest.split_once(' ').unwrap_or((rest, ""));
    (path.to_string(), rest.to_string())
}

/// Where the twin of `shaders/<shader>` lies: `src/` and the same path with `.rs`, the CPU
/// backend's folder for `backends/`; `None` for the test kernels (`tests/`).
fn mirrored(shader: &str) -> Option<String> {
    let stem = shader.strip_suffix(".wgsl")?;
    if stem.starts_with("tests/") {
        return None;
    }
    Some(match stem.strip_prefix("backends/") {
        Some(rest) => format!("src/backends/cpu/{rest}.rs"),
        None => format!("src/{stem}.rs"),
    })
}

#[test]
fn every_shader_names_an_existing_twin_at_the_mirrored_path() {
    let mut wrong = Vec::new();
    for shader in shader_paths() {
        if !shader.ends_with(".wgsl") {
            wrong.push(format!("shaders/{shader}: not a .wgsl file"));
            continue;
        }
        let (path, rest) = twin(&shader);
        if !path.starts_with("src/") || !path.ends_with(".rs") || !root().join(&path).is_file() {
            wrong.push(format!("shaders/{shader}: the twin {path} is not a file under src/"));
            continue;
        }
        match mirrored(&shader) {
            Some(expected) if expected != path => {
                wrong.push(format!(
                    "shaders/{shader}: the twin is {path}, the mirrored path {expected}"
                ));
            }
            Some(_) => {}
            // A test kernel names the function it mirrors: `<path> (`Type::function`) …`.
            None => match rest.strip_prefix("(`").and_then(|r| r.split_once("`)")) {
                Some((item, _)) => {
                    let rust = std::fs::read_to_string(root().join(&path)).unwrap();
                    let (owner, function) = item.rsplit_once("::").unwrap_or(("", item));
                    let owner_found = owner.is_empty()
                        || rust.contains(&format!("struct {owner}"))
                        || rust.contains(&format!("impl {owner}"));
                    if !owner_found || !rust.contains(&format!("fn {function}(")) {
                        wrong.push(format!("shaders/{shader}: {path} has no `{item}`"));
                    }
                }
                None => wrong.push(format!(
                    "shaders/{shader}: a test kernel names what it mirrors: `{TWIN}{path} (`Type::function`) …`"
                )),
            },
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn no_two_shaders_share_a_name() {
    let mut by_stem: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for shader in shader_paths() {
        let stem = Path::new(&shader).file_stem().unwrap().to_str().unwrap().to_string();
        by_stem.entry(stem).or_default().push(shader);
    }
    let shared: Vec<_> = by_stem.values().filter(|v| v.len() > 1).collect();
    assert!(shared.is_empty(), "shaders sharing a name: {shared:?}");
}

#[test]
fn every_shader_is_assembled_from_the_file_on_disk() {
    let tables: Vec<(&str, &str)> = SHADER_FILES.iter().chain(&SIGNAL_FILES).copied().collect();
    for (path, text) in &tables {
        let disk = std::fs::read_to_string(root().join("shaders").join(path))
            .unwrap_or_else(|e| panic!("shaders/{path} of the tables: {e}"));
        assert_eq!(&disk, text, "shaders/{path}");
    }
    for table in [&SHADER_FILES[..], &SIGNAL_FILES[..]] {
        let paths: BTreeSet<&str> = table.iter().map(|(p, _)| *p).collect();
        assert_eq!(paths.len(), table.len(), "a file twice in one table");
    }
    let assembled: BTreeSet<&str> = tables.iter().map(|(p, _)| *p).collect();
    let orphans: Vec<String> = shader_paths()
        .into_iter()
        .filter(|p| !assembled.contains(p.as_str()))
        .collect();
    assert!(
        orphans.is_empty(),
        "in no table of src/backends/gpu/shaders.rs: {orphans:?}"
    );
    // Every file appears under its marker, in table order.
    for (text, table) in [
        (source(Precision::F32), &SHADER_FILES[..]),
        (signal_source(), &SIGNAL_FILES[..]),
    ] {
        let markers: Vec<&str> = text.lines().filter(|l| l.starts_with("// ---- shaders/")).collect();
        let expected: Vec<String> = table.iter().map(|(p, _)| format!("// ---- shaders/{p} ----")).collect();
        assert_eq!(markers, expected);
    }
}

/// The names the shader files define at module scope with `const` or `override`.
fn wgsl_constants(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix("const ").or_else(|| l.strip_prefix("override ")))
        .map(|l| {
            l.split(|c: char| c == ':' || c == '=' || c.is_whitespace())
                .next()
                .unwrap()
                .to_string()
        })
        .collect()
}

#[test]
fn the_constants_shared_with_rust_are_generated_and_written_nowhere_in_wgsl() {
    let shared: BTreeMap<&str, u32> = SHARED_CONSTANTS
        .iter()
        .flat_map(|(_, cs)| cs.iter().map(|c| (c.name, c.value)))
        .collect();
    let count: usize = SHARED_CONSTANTS.iter().map(|(_, cs)| cs.len()).sum();
    assert_eq!(shared.len(), count, "a shared constant twice");
    for (file, _) in &SHARED_CONSTANTS {
        assert!(root().join(file).is_file(), "{file}");
    }
    for (path, text) in SHADER_FILES.iter().chain(&SIGNAL_FILES) {
        let copies: Vec<String> = wgsl_constants(text)
            .into_iter()
            .filter(|n| shared.contains_key(n.as_str()))
            .collect();
        assert!(
            copies.is_empty(),
            "shaders/{path} writes shared constants by hand: {copies:?}"
        );
    }
    // The generated WGSL opens both modules, and each constant has its Rust value there.
    let prelude = shared_constants_wgsl();
    for text in [source(Precision::F32), source(Precision::F64), signal_source()] {
        assert!(text.starts_with(&prelude));
    }
    let module = validate(&source(Precision::F64), Precision::F64).unwrap();
    let mut found = BTreeMap::new();
    for (_, c) in module.constants.iter() {
        let Some(name) = c.name.as_deref() else { continue };
        if let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] {
            found.insert(name, v);
        }
    }
    for (name, value) in &shared {
        assert_eq!(found.get(name), Some(value), "WGSL const {name}");
    }
}

/// The compute entry points of `module`.
fn entry_points(module: &naga::Module) -> Vec<&str> {
    module
        .entry_points
        .iter()
        .map(|e| {
            assert_eq!(e.stage, naga::ShaderStage::Compute, "{}", e.name);
            e.name.as_str()
        })
        .collect()
}

/// The bound globals of `module`: (group, binding, name).
fn bindings(module: &naga::Module) -> BTreeSet<(u32, u32, String)> {
    module
        .global_variables
        .iter()
        .filter_map(|(_, g)| {
            let b = g.binding.as_ref()?;
            Some((b.group, b.binding, g.name.clone().unwrap_or_default()))
        })
        .collect()
}

/// The host's table, in group 0.
fn host(table: &[(u32, &str)]) -> BTreeSet<(u32, u32, String)> {
    let slots: BTreeSet<u32> = table.iter().map(|(b, _)| *b).collect();
    assert_eq!(slots.len(), table.len(), "a binding twice in {table:?}");
    table.iter().map(|(b, name)| (0, *b, name.to_string())).collect()
}

#[test]
fn the_modules_have_the_entry_points_and_bindings_the_host_names() {
    for precision in [Precision::F32, Precision::F64] {
        let module = validate(&source(precision), precision).unwrap();
        assert_eq!(entry_points(&module), [ENTRY_POINT], "{precision:?}");
        assert_eq!(bindings(&module), host(&BINDINGS), "{precision:?}: module vs BINDINGS");
    }
    // The runner binds buffer i at binding i.
    assert!(BINDINGS.iter().enumerate().all(|(i, (b, _))| *b as usize == i));
    let module = validate(&signal_source(), Precision::F32).unwrap();
    assert_eq!(entry_points(&module), [SIGNAL_ENTRY_POINT]);
    assert_eq!(bindings(&module), host(&SIGNAL_BINDINGS), "module vs SIGNAL_BINDINGS");
}
