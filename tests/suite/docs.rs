//! The docs show what they say: every relative link in README.md and `docs/*.md` names a file
//! git tracks (an untracked image is broken in every clone), `docs/architecture.md` names every
//! engine module, and the module graph has the shape it draws (no import circles).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use super::helpers::root;

/// The files git tracks, relative to the repository root.
fn tracked() -> BTreeSet<PathBuf> {
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root())
        .output()
        .expect("git ls-files: the docs test needs git and a checkout");
    assert!(out.status.success(), "git ls-files failed: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
        .split(|&b| b == 0)
        .filter(|p| !p.is_empty())
        .map(|p| PathBuf::from(String::from_utf8_lossy(p).as_ref()))
        .collect()
}

/// The Markdown files whose links are checked: README.md and every `docs/*.md` (and below).
fn markdown_files(tracked: &BTreeSet<PathBuf>) -> Vec<PathBuf> {
    tracked
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| p == &Path::new("README.md") || p.starts_with("docs"))
        .cloned()
        .collect()
}

/// The targets of inline links and images, `[text](target)` and `![alt](target)`, outside code
/// spans and fenced blocks.
fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || line.starts_with("    ") {
            continue;
        }
        // Drop code spans: what is inside backticks is not a link.
        let mut plain = String::new();
        for (k, part) in line.split('`').enumerate() {
            if k % 2 == 0 {
                plain.push_str(part);
            }
        }
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((n + 1, after[..end].trim().to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// Broken relative links: (file, line, target) whose file is not tracked.
fn broken_links(tracked: &BTreeSet<PathBuf>) -> Vec<String> {
    let mut broken = Vec::new();
    for md in markdown_files(tracked) {
        let text = std::fs::read_to_string(root().join(&md)).unwrap();
        for (line, target) in link_targets(&text) {
            let target = target.split_whitespace().next().unwrap_or("").to_string();
            if target.is_empty() || target.starts_with('#') || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let file = target.split('#').next().unwrap_or("");
            let resolved = normalise(&md.parent().unwrap_or(Path::new("")).join(file));
            let is_tracked_dir = tracked.iter().any(|t| t.starts_with(&resolved) && t != &resolved);
            if !tracked.contains(&resolved) && !is_tracked_dir {
                broken.push(format!("{}:{line}: ({target}) is not a tracked file", md.display()));
            }
        }
    }
    broken
}

/// `a/b/../c` → `a/c` (links are relative to their file's folder).
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

#[test]
fn every_relative_link_in_the_docs_is_a_tracked_file() {
    let tracked = tracked();
    let broken = broken_links(&tracked);
    assert!(broken.is_empty(), "links to files a clone does not have:\n{}", broken.join("\n"));
    // The check can fail: the same tree without one of the images the docs show.
    let image = tracked
        .iter()
        .find(|p| p.starts_with("docs") && p.extension().is_some_and(|e| e == "png"))
        .cloned()
        .expect("the docs show at least one tracked image");
    let mut without = tracked.clone();
    without.remove(&image);
    let found = broken_links(&without);
    assert!(
        found.iter().any(|b| b.contains(image.file_name().unwrap().to_str().unwrap())),
        "removing {} from the tracked files broke no link: {found:?}",
        image.display()
    );
}

#[test]
fn the_readme_opens_with_a_screenshot() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let head: String = readme.lines().take(12).collect::<Vec<_>>().join("\n");
    assert!(head.contains("!["), "README.md shows no image near its top");
}

/// Every engine source file as a module path (`render/surfcache.rs`, `level/io/mod.rs`).
fn engine_modules() -> Vec<String> {
    fn walk(dir: &Path, base: &Path, out: &mut Vec<String>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().collect();
        entries.sort_by_key(std::fs::DirEntry::path);
        for e in entries {
            let p = e.path();
            if p.is_dir() {
                walk(&p, base, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p.strip_prefix(base).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    let mut out = Vec::new();
    let base = root().join("engine/src");
    walk(&base, &base, &mut out);
    out
}

#[test]
fn the_architecture_doc_names_every_engine_module() {
    let doc = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let mut missing = Vec::new();
    for m in engine_modules() {
        // The crate root, and unit-test modules (`texel/tests.rs`), are not modules of the design.
        if m == "lib.rs" || m.ends_with("/tests.rs") {
            continue;
        }
        // A module is named by its file (`surfcache.rs`) or, for `mod.rs`, by its folder
        // (`io/`); a file whose name two folders share must be named with its folder.
        let p = Path::new(&m);
        let file = p.file_name().unwrap().to_string_lossy().into_owned();
        let named = if file == "mod.rs" {
            let folder = p.parent().unwrap().to_string_lossy().into_owned();
            let last = folder.rsplit('/').next().unwrap().to_string();
            doc.contains(&format!("`{last}`"))
                || doc.contains(&format!("{last}/"))
                || doc.contains(&format!("**`{last}`**"))
        } else {
            let parent = p.parent().map(|d| d.to_string_lossy().into_owned()).unwrap_or_default();
            let last = parent.rsplit('/').next().unwrap_or("");
            doc.contains(&m)
                || (!last.is_empty() && doc.contains(&format!("{last}/{file}")))
                || doc.contains(&format!("`{file}`"))
                || doc.contains(&format!("({file}"))
                || doc.contains(&format!(" {file}"))
                || doc.contains(&format!("`{}`", file.trim_end_matches(".rs")))
        };
        if !named {
            missing.push(m);
        }
    }
    assert!(missing.is_empty(), "docs/architecture.md does not name these engine modules: {missing:?}");
}

/// The engine's modules and the modules each one names with `crate::` or `super::` paths, at
/// the granularity of `docs/architecture.md`'s layers (top-level modules) and, inside `render`,
/// `source/wad` and `compile`, of their files.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for m in engine_modules() {
        let text = std::fs::read_to_string(root().join("engine/src").join(&m)).unwrap();
        let code: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .take_while(|l| !l.contains("#[cfg(test)]"))
            .collect::<Vec<_>>()
            .join("\n");
        let me = m.trim_end_matches(".rs").trim_end_matches("/mod").to_string();
        let entry = graph.entry(me.clone()).or_default();
        // `super::` names the module's parent: `render` from `render/texture.rs` and from
        // `render/methods/mod.rs`, the crate root from `render/mod.rs`.
        let parent: Vec<&str> = {
            let mut f: Vec<&str> = me.split('/').collect();
            f.pop();
            f
        };
        for (prefix, base) in [("crate::", Vec::new()), ("super::", parent.clone())] {
            let mut rest = code.as_str();
            while let Some(i) = rest.find(prefix) {
                let before = rest[..i].chars().last();
                rest = &rest[i + prefix.len()..];
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue;
                }
                let mut path = base.clone();
                let mut tail = rest;
                if prefix == "super::" {
                    while let Some(t) = tail.strip_prefix("super::") {
                        path.pop();
                        tail = t;
                    }
                }
                for t in targets(&path, tail) {
                    if t != me {
                        entry.insert(t);
                    }
                }
            }
        }
    }
    graph
}

/// The modules a path after `crate::`/`super::` names, starting in `base`: `a::b::Item` names
/// the deepest of `a`, `a/b` that is a module file; `a::{b::X, c}` names each of the group's.
fn targets(base: &[&str], tail: &str) -> Vec<String> {
    let head_len = tail.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(tail.len());
    let head = &tail[..head_len];
    let mut target: Vec<String> = base.iter().map(|s| (*s).to_string()).collect();
    for n in head.split("::").filter(|s| !s.is_empty()) {
        let candidate = if target.is_empty() { n.to_string() } else { format!("{}/{n}", target.join("/")) };
        let exists = root().join("engine/src").join(format!("{candidate}.rs")).exists()
            || root().join("engine/src").join(&candidate).join("mod.rs").exists();
        if !exists {
            break;
        }
        target.push(n.to_string());
    }
    let rest = &tail[head_len..];
    if head.ends_with("::") && rest.starts_with('{') {
        // A group: its items, one level deep, each from where the group stands.
        let (mut depth, mut end) = (0, rest.len());
        for (i, c) in rest.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = i;
                        break;
                    }
                }
                _ => {}
            }
        }
        let here: Vec<&str> = target.iter().map(String::as_str).collect();
        let mut out = Vec::new();
        let mut level = 0;
        let mut item_start = 1;
        let inner = &rest[..end];
        for (i, c) in inner.char_indices().skip(1) {
            match c {
                '{' => level += 1,
                '}' => level -= 1,
                ',' if level == 0 => {
                    out.extend(targets(&here, inner[item_start..i].trim()));
                    item_start = i + 1;
                }
                _ => {}
            }
        }
        out.extend(targets(&here, inner[item_start..].trim()));
        if out.is_empty() && !target.is_empty() {
            out.push(target.join("/"));
        }
        return out;
    }
    if target.is_empty() {
        Vec::new()
    } else {
        vec![target.join("/")]
    }
}

/// The layer of a module path: its top-level module.
fn layer(m: &str) -> &str {
    m.split('/').next().unwrap()
}

/// A cycle in `edges` (a path that returns to its start), if there is one.
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|s| s == m).unwrap();
                    let mut c = stack[i..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, edges, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in edges.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, edges, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_import_circles_between_or_inside_the_engine_modules() {
    let graph = imports();
    // Between layers: the top-level modules.
    let mut layers: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, tos) in &graph {
        let e = layers.entry(layer(from).to_string()).or_default();
        for t in tos {
            if layer(t) != layer(from) {
                e.insert(layer(t).to_string());
            }
        }
    }
    assert_eq!(find_cycle(&layers), None, "an import circle between the engine's layers ({layers:?})");
    // Inside every folder: its direct children, each sub-folder taken whole (its files' imports
    // are the folder's), so a circle through a folder's re-exports is a circle too. A child's use
    // of its folder's own `mod.rs` (`super::Type`) is the tree's shape, not an edge.
    let folders: BTreeSet<String> = graph
        .keys()
        .flat_map(|m| {
            let parts: Vec<&str> = m.split('/').collect();
            (1..parts.len()).map(move |k| parts[..k].join("/"))
        })
        .collect();
    for folder in &folders {
        let child_of = |m: &str| -> Option<String> {
            let rest = m.strip_prefix(&format!("{folder}/"))?;
            Some(format!("{folder}/{}", rest.split('/').next().unwrap()))
        };
        let mut inside: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (from, tos) in &graph {
            let Some(a) = child_of(from) else { continue };
            let e = inside.entry(a.clone()).or_default();
            for t in tos {
                if let Some(b) = child_of(t) {
                    if b != a {
                        e.insert(b);
                    }
                }
            }
        }
        assert_eq!(find_cycle(&inside), None, "an import circle inside `{folder}`");
    }
    // The layers' order as docs/architecture.md states it.
    let lower = ["geom", "bits", "rng", "diag", "atomic", "materials"];
    for l in lower {
        let uses: Vec<&String> = layers.get(l).into_iter().flatten().filter(|t| !lower.contains(&t.as_str())).collect();
        assert!(uses.is_empty(), "`{l}` is a bottom layer but uses {uses:?}");
    }
    for (l, forbidden) in
        [("render", "compile"), ("level", "compile"), ("level", "render"), ("source", "compile"), ("vis", "render")]
    {
        assert!(
            !layers.get(l).is_some_and(|t| t.contains(forbidden)),
            "`{l}` reaches up into `{forbidden}` ({:?})",
            graph
                .iter()
                .filter(|(f, ts)| layer(f) == l && ts.iter().any(|t| layer(t) == forbidden))
                .map(|(f, _)| f)
                .collect::<Vec<_>>()
        );
    }
}
