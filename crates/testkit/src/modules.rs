//! The module graph of a crate's sources, and its cycles: "no two modules import each other"
//! (CONTRIBUTING) checked on the text. A module is a file (`a.rs`, `a/b.rs`, `a/mod.rs`); an edge
//! `a -> b` is a path `crate::b...` or `super::b...` in `a` that names module `b` (the longest
//! module prefix of the path). Paths to a parent module's own items (its re-exports) and the
//! `lib.rs`/`mod.rs` files themselves, which only declare and re-export, are left out; so are
//! comments and a file's unit tests (its `#[cfg(test)] mod tests`, last in the file by our
//! convention: a test may use a test fixture that imports the module under test).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module path (`sweep::cell`) to the modules it names.
pub type Graph = BTreeMap<String, BTreeSet<String>>;

/// The module path of a source file relative to `src` (`None` for `lib.rs`, `main.rs`).
fn module_of(rel: &Path) -> Option<String> {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    if parts.is_empty() || (parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main")) {
        return None;
    }
    Some(parts.join("::"))
}

/// Whether `rel` is a file that only declares and re-exports (`lib.rs`, `main.rs`, `mod.rs`).
fn is_root(rel: &Path) -> bool {
    matches!(
        rel.file_name().and_then(|n| n.to_str()),
        Some("lib.rs" | "main.rs" | "mod.rs")
    ) && rel.components().count() >= 1
}

fn sources(src: &Path, dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(src, &p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p.strip_prefix(src).unwrap().to_path_buf());
        }
    }
}

/// The text of a file without its comments (`//` to the end of a line; block comments).
fn code_of(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.find('\n').map_or("", |i| &r[i..]);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.find("*/").map_or("", |i| &r[i + 2..]);
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// `code` up to its unit-test module (`#[cfg(test)]` then `mod tests`).
fn without_tests(code: &str) -> String {
    let mut at = 0;
    while let Some(i) = code[at..].find("#[cfg(test)]") {
        let i = at + i;
        let after = code[i + "#[cfg(test)]".len()..].trim_start();
        if after.starts_with("mod tests") {
            return code[..i].to_string();
        }
        at = i + 1;
    }
    code.to_string()
}

/// The paths after `prefix::` in `code`: `a::b` for `prefix::a::b::Item`, and each member of a
/// `prefix::{a, b::c}` group.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let word = |s: &str| -> Vec<String> {
        s.split("::")
            .map(|p| p.trim().to_string())
            .take_while(|p| {
                !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            })
            .collect()
    };
    let mut from = 0;
    while let Some(i) = code[from..].find(prefix) {
        let at = from + i;
        from = at + prefix.len();
        // A whole word: not `xcrate::`.
        if at > 0 {
            let before = code[..at].chars().next_back().unwrap();
            if before.is_ascii_alphanumeric() || before == '_' {
                continue;
            }
        }
        let tail = &code[from..];
        if let Some(group) = tail.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for member in group[..end].split(',') {
                out.push(word(member.trim()));
            }
        } else {
            let end = tail
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            out.push(word(&tail[..end]));
        }
    }
    out
}

/// The module graph of the crate whose sources are under `src`.
pub fn graph(src: &Path) -> Graph {
    let mut files = Vec::new();
    sources(src, src, &mut files);
    let modules: BTreeSet<String> = files.iter().filter_map(|f| module_of(f)).collect();
    let mut g = Graph::new();
    for f in &files {
        let Some(m) = module_of(f) else { continue };
        g.entry(m.clone()).or_default();
        if is_root(f) && f.file_name().is_some_and(|n| n == "mod.rs") {
            continue;
        }
        let code = without_tests(&code_of(
            &std::fs::read_to_string(src.join(f)).unwrap_or_default(),
        ));
        let parent: Vec<&str> = m.split("::").collect();
        let parent = &parent[..parent.len() - 1];
        let mut add = |path: Vec<String>| {
            // The longest prefix of `path` that is a module other than `m` and its ancestors.
            for k in (1..=path.len()).rev() {
                let target = path[..k].join("::");
                if modules.contains(&target) {
                    let ancestor = m.starts_with(&format!("{target}::"));
                    if target != m && !ancestor {
                        g.get_mut(&m).unwrap().insert(target);
                    }
                    return;
                }
            }
        };
        for p in paths_after(&code, "crate::") {
            add(p);
        }
        for p in paths_after(&code, "super::") {
            let mut full: Vec<String> = parent.iter().map(|s| s.to_string()).collect();
            full.extend(p);
            add(full);
        }
    }
    g
}

/// Every module that lies on a cycle, with one cycle through it (`a -> b -> a`), sorted.
pub fn cycles(g: &Graph) -> Vec<String> {
    let mut found = Vec::new();
    for start in g.keys() {
        // Depth-first search for a path back to `start`.
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut seen = BTreeSet::new();
        while let Some((at, path)) = stack.pop() {
            for next in g.get(&at).into_iter().flatten() {
                if next == start {
                    let mut p = path.clone();
                    p.push(start.clone());
                    found.push(p.join(" -> "));
                    stack.clear();
                    break;
                }
                if seen.insert(next.clone()) {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(root: &Path, files: &[(&str, &str)]) {
        let _ = std::fs::remove_dir_all(root);
        for (f, text) in files {
            let p = root.join(f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
    }

    #[test]
    fn a_made_up_cycle_is_found_and_a_chain_is_not() {
        let root = std::env::temp_dir().join(format!("ivf-testkit-modules-{}", std::process::id()));
        write(
            &root,
            &[
                (
                    "lib.rs",
                    "pub mod a;\npub mod b;\npub mod c;\npub mod sub;\npub use a::A;\n",
                ),
                (
                    "a.rs",
                    "use crate::b::B;\n// crate::c::C in a comment is no import\n",
                ),
                ("b.rs", "use crate::{c, sub::leaf};\n"),
                ("c.rs", "pub struct C;\n"),
                ("sub/mod.rs", "pub mod leaf;\npub use leaf::L;\n"),
                ("sub/leaf.rs", "use super::L;\nuse crate::c::C;\n"),
            ],
        );
        let g = graph(&root);
        assert_eq!(g["a"], BTreeSet::from(["b".to_string()]));
        assert_eq!(
            g["b"],
            BTreeSet::from(["c".to_string(), "sub::leaf".to_string()])
        );
        assert!(cycles(&g).is_empty(), "{:?}", cycles(&g));
        // c imports a: a -> b -> c -> a.
        std::fs::write(root.join("c.rs"), "use crate::a::A;\n").unwrap();
        let c = cycles(&graph(&root));
        assert!(c.contains(&"a -> b -> c -> a".to_string()), "{c:?}");
        // Two siblings naming each other through super::.
        std::fs::write(root.join("c.rs"), "pub struct C;\n").unwrap();
        std::fs::write(root.join("sub/other.rs"), "use super::leaf::X;\n").unwrap();
        std::fs::write(root.join("sub/leaf.rs"), "use super::other::Y;\n").unwrap();
        let c = cycles(&graph(&root));
        assert!(
            c.contains(&"sub::leaf -> sub::other -> sub::leaf".to_string()),
            "{c:?}"
        );
        // A unit test of c using a fixture that imports c is no cycle; the same import above
        // the tests is.
        std::fs::write(root.join("sub/other.rs"), "pub struct Y;\n").unwrap();
        std::fs::write(root.join("fixture.rs"), "use crate::c::C;\n").unwrap();
        let tested = "pub struct C;\n#[cfg(test)]\nmod tests {\n    use crate::fixture::F;\n}\n";
        std::fs::write(root.join("c.rs"), tested).unwrap();
        assert!(
            cycles(&graph(&root)).is_empty(),
            "{:?}",
            cycles(&graph(&root))
        );
        std::fs::write(root.join("c.rs"), "use crate::fixture::F;\npub struct C;\n").unwrap();
        let c = cycles(&graph(&root));
        assert!(c.contains(&"c -> fixture -> c".to_string()), "{c:?}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
