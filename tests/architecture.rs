//! The architecture as a test: the graph of top-level modules of `src/` (model, sampling,
//! stats, fatigue, output, integration, backends, scenario, study, run, cli, …) has no
//! cycle, however long. Every `crate::` and `super::` path in the code (comments excluded)
//! counts as an edge from the file's top-level module to the module it names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file below `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// The module path of a file below `src/`: `a/b.rs` → `[a, b]`, `a/mod.rs` and `a.rs` → `[a]`,
/// the crate root (`lib.rs`, `main.rs`) → `[]`.
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") || parts == ["lib"] || parts == ["main"] {
        parts.pop();
    }
    parts
}

/// The top-level modules that the code of a file at `module` names, through `crate::x` and
/// `super::…::x` paths (comments are not code).
fn named_modules(code: &str, module: &[String]) -> BTreeSet<String> {
    let mut named = BTreeSet::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or_default();
        for (i, _) in line.match_indices("crate::") {
            if let Some(name) = ident(&line[i + "crate::".len()..]) {
                named.insert(name);
            }
        }
        let mut rest = line;
        while let Some(i) = rest.find("super::") {
            let mut tail = &rest[i..];
            let mut ups = 0;
            while let Some(t) = tail.strip_prefix("super::") {
                ups += 1;
                tail = t;
            }
            let mut target: Vec<String> = module[..module.len().saturating_sub(ups)].to_vec();
            if let Some(name) = ident(tail) {
                target.push(name);
            }
            if let Some(top) = target.first() {
                named.insert(top.clone());
            }
            rest = &rest[i + "super::".len()..];
        }
    }
    named
}

/// The identifier at the start of `text`.
fn ident(text: &str) -> Option<String> {
    let name: String = text.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
    (!name.is_empty()).then_some(name)
}

/// Top-level module → the top-level modules it uses (itself excluded).
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in rust_files(&src) {
        let module = module_path(file.strip_prefix(&src).unwrap());
        let Some(top) = module.first().cloned() else { continue };
        let code = std::fs::read_to_string(&file).unwrap();
        let edges = graph.entry(top.clone()).or_default();
        edges.extend(named_modules(&code, &module).into_iter().filter(|m| *m != top));
    }
    graph
}

/// A cycle of `graph`, if it has one (depth-first search with the path on the stack).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        done: &mut BTreeSet<String>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(start) = path.iter().position(|n| n == node) {
            let mut cycle = path[start..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, done, path) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut done, &mut Vec::new()))
}

#[test]
fn top_level_modules_form_no_cycle() {
    let graph = module_graph();
    for m in ["model", "integration", "backends", "study", "cli"] {
        assert!(graph.contains_key(m), "module {m} not found in {graph:?}");
    }
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "the modules of src/ form a cycle: {}\ngraph: {graph:#?}",
            cycle.join(" → ")
        );
    }
}

#[test]
fn the_layers_depend_downwards_only() {
    let graph = module_graph();
    let uses = |m: &str| graph.get(m).cloned().unwrap_or_default();
    assert!(uses("model").is_empty(), "the model is pure: {:?}", uses("model"));
    for below in [
        "model",
        "sampling",
        "stats",
        "fatigue",
        "output",
        "integration",
        "backends",
    ] {
        for above in ["study", "run", "cli", "scenario"] {
            assert!(!uses(below).contains(above), "{below} uses {above}");
        }
    }
    assert!(!uses("study").contains("cli") && !uses("run").contains("cli"));
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let graph: BTreeMap<String, BTreeSet<String>> =
        [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")]
            .iter()
            .fold(BTreeMap::new(), |mut g, (from, to)| {
                g.entry(from.to_string()).or_default().insert(to.to_string());
                g
            });
    assert_eq!(find_cycle(&graph).unwrap().join(" "), "a b c a");
    let module = module_path(Path::new("study/engine.rs"));
    assert_eq!(module, ["study", "engine"]);
    let named = named_modules("use super::plan::X; use crate::backends::Y; // crate::cli", &module);
    assert_eq!(named, ["backends", "study"].iter().map(|s| s.to_string()).collect());
    let root = module_path(Path::new("study/mod.rs"));
    assert_eq!(
        named_modules("use super::scenario::X;", &root),
        ["scenario".to_string()].into()
    );
}
