//! The library's layers, checked on its source: every `crate::…` path in non-test code names a
//! module of the same layer or a lower one (vocabulary → scene → gpu → passes → core → host API
//! → harness, README "Layout"), and the passes' imports of each other have no cycle. Comments
//! (doc links included) and `#[cfg(test)]` code are not imports and are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module's layer, lowest first.
const LAYERS: &[(&str, u32)] = &[
    // The vocabulary and utilities with no GPU or scene dependency.
    ("error", 0),
    ("options", 0),
    ("slots", 0),
    ("compare", 0),
    ("image", 0),
    // The scene (the world), the camera's view, the light's frustum, the CPU reference.
    ("scene", 1),
    ("view", 1),
    ("light", 1),
    ("physics", 1),
    // The GPU context and read-backs.
    ("gpu", 2),
    ("readbacks", 2),
    // One module per pass, and the adaptive schedule.
    ("passes", 3),
    ("schedule", 3),
    ("core", 4),
    ("volumetrics", 5),
    ("renderer", 6),
    ("lib", 7),
];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of `text` without comments and without everything from the first
/// `#[cfg(test)]` on (test modules sit at the end of their files).
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The identifiers following `prefix` in `code` (`crate::passes::frame` with prefix
/// `crate::` gives `passes`).
fn after<'a>(code: &'a str, prefix: &str) -> Vec<&'a str> {
    code.match_indices(prefix)
        .map(|(i, _)| {
            let rest = &code[i + prefix.len()..];
            let end = rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

#[test]
fn imports_only_go_down_the_layers_and_the_passes_have_no_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    let mut upward = Vec::new();
    let mut passes: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel.iter().next().unwrap().to_str().unwrap().trim_end_matches(".rs");
        let own = *layer.get(top).unwrap_or_else(|| panic!("{} is in no layer: add it to LAYERS", rel.display()));
        let code = code(&std::fs::read_to_string(f).unwrap());
        for used in after(&code, "crate::") {
            if let Some(&l) = layer.get(used) {
                if l > own {
                    upward.push(format!("{} (layer {own}) uses crate::{used} (layer {l})", rel.display()));
                }
            }
        }
        if top == "passes" {
            let name = rel.file_stem().unwrap().to_str().unwrap().to_string();
            let mut uses: BTreeSet<String> = after(&code, "super::").into_iter().map(str::to_string).collect();
            uses.extend(after(&code, "crate::passes::").into_iter().map(str::to_string));
            uses.remove(&name);
            passes.insert(name, uses);
        }
    }
    assert!(upward.is_empty(), "imports up the layers:\n{}", upward.join("\n"));
    // A cycle among the passes: depth-first search for a back edge.
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(n) {
            Some(1) => {
                let at = path.iter().position(|p| p == n).unwrap();
                return Some(path[at..].iter().cloned().chain([n.to_string()]).collect());
            }
            Some(2) => return None,
            _ => {}
        }
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten().filter(|m| g.contains_key(*m) && m.as_str() != "mod") {
            if let Some(c) = visit(m, g, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in passes.keys().filter(|n| n.as_str() != "mod") {
        if let Some(cycle) = visit(n, &passes, &mut state, &mut Vec::new()) {
            panic!("the passes import each other in a cycle: {}", cycle.join(" -> "));
        }
    }
    assert!(passes.len() > 15, "found only {} pass modules: is the source tree where it was?", passes.len());
}
