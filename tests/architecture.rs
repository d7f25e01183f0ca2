//! Data flows one way: no two top-level modules of the library import each other, directly
//! or through others. The graph is read from the sources: a module `M` (the file
//! `src/M.rs` or the folder `src/M/`) depends on `N` when its code names `crate::N` (a
//! `use` or a path), doc comments and line comments left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules and the files of each.
fn modules(src: &Path) -> BTreeMap<String, Vec<std::path::PathBuf>> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(src).unwrap().flatten() {
        let path = entry.path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if ["lib", "main", "cli"].contains(&name.as_str()) {
            continue;
        }
        let mut files = Vec::new();
        if path.is_dir() {
            let mut stack = vec![path.clone()];
            while let Some(dir) = stack.pop() {
                for e in std::fs::read_dir(&dir).unwrap().flatten() {
                    let p = e.path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|x| x == "rs") {
                        files.push(p);
                    }
                }
            }
        } else if path.extension().is_some_and(|x| x == "rs") {
            files.push(path.clone());
        }
        out.entry(name).or_insert_with(Vec::new).extend(files);
    }
    out
}

/// The code of a file without comments (a `//` to the end of its line) and without its
/// `#[cfg(test)]` module (tests may reach anywhere).
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The modules `text` names as `crate::NAME`, including `use crate::{a, b::c}`.
fn named(text: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = text;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        let group = if let Some(inner) = rest.strip_prefix('{') {
            // `crate::{a, b::c, d}`: the first word of each item.
            let end = inner.find('}').unwrap_or(inner.len());
            inner[..end].to_string()
        } else {
            rest.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        };
        for item in group.split(',') {
            let word: String = item
                .trim()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if known.contains(&word) {
                out.insert(word);
            }
        }
    }
    out
}

/// Fails, naming each, when some module of `known` lies on an import cycle of `graph`.
fn assert_no_cycle(
    graph: &BTreeMap<String, BTreeSet<String>>,
    known: &BTreeSet<String>,
    what: &str,
) {
    let cycles: Vec<Vec<String>> = known.iter().filter_map(|m| cycle_from(graph, m)).collect();
    assert!(
        cycles.is_empty(),
        "import cycles {what}: {}",
        cycles
            .iter()
            .map(|c| c.join(" → "))
            .collect::<Vec<_>>()
            .join("; ")
    );
}

/// A cycle through `start`, if one exists, as the modules along it.
fn cycle_from(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((node, path)) = stack.pop() {
        for next in graph.get(&node).into_iter().flatten() {
            if next == start {
                let mut c = path.clone();
                c.push(start.to_string());
                return Some(c);
            }
            if seen.insert(next.clone()) {
                let mut p = path.clone();
                p.push(next.clone());
                stack.push((next.clone(), p));
            }
        }
    }
    None
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&src);
    let known: BTreeSet<String> = mods.keys().cloned().collect();
    assert!(known.len() > 20, "the modules were found: {known:?}");
    let mut graph = BTreeMap::new();
    for (m, files) in &mods {
        let mut deps = BTreeSet::new();
        for f in files {
            deps.extend(named(&code(&std::fs::read_to_string(f).unwrap()), &known));
        }
        deps.remove(m);
        graph.insert(m.clone(), deps);
    }
    // The edges this test must see, so that a parser that found nothing cannot pass.
    for (from, to) in [
        ("pipeline", "export"),
        ("bake", "solid_space"),
        ("vdf", "noise_space"),
    ] {
        assert!(
            graph[from].contains(to),
            "{from} → {to} not found: {graph:?}"
        );
    }
    assert_no_cycle(&graph, &known, "between top-level modules");
}

#[test]
fn the_parser_sees_a_cycle() {
    let known: BTreeSet<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
    assert_eq!(
        named("use crate::{a::X, b};\nlet y = crate::c::f();", &known),
        known
    );
    let graph: BTreeMap<String, BTreeSet<String>> =
        [("a", vec!["b"]), ("b", vec!["c"]), ("c", vec!["a"])]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
            .collect();
    assert!(cycle_from(&graph, "a").is_some());
    let mut acyclic = graph.clone();
    acyclic.get_mut("c").unwrap().clear();
    assert!(cycle_from(&acyclic, "a").is_none());
}

/// The Blender extension's modules import one another one way too: every `from . import`
/// of every module (at its top or inside a function), and no cycle among them.
#[test]
fn no_import_cycle_in_the_blender_extension() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/blender/extension/gasvdb");
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let p = e.path();
        let (Some(stem), Some("py")) = (
            p.file_stem().and_then(|s| s.to_str()),
            p.extension().and_then(|s| s.to_str()),
        ) else {
            continue;
        };
        let text = std::fs::read_to_string(&p).unwrap();
        let deps: BTreeSet<String> = text
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("from . import "))
            .flat_map(|names| names.split(','))
            .map(|n| n.split_whitespace().next().unwrap_or("").to_string())
            .filter(|n| !n.is_empty())
            .collect();
        graph.insert(stem.to_string(), deps);
    }
    assert!(
        graph.get("preview").is_some_and(|d| d.contains("sources")),
        "the imports were read: {graph:?}"
    );
    let known: BTreeSet<String> = graph.keys().cloned().collect();
    assert_no_cycle(&graph, &known, "in the extension");
}
