//! No circle among the modules: the core's top-level modules (the files and folders directly
//! under `src/`) and the app's (those directly under the workspace's `src/app/`) each form a
//! graph without cycles, so every module reads only what lies below it.
//!
//! An edge a → b is a path in a's code that names b: `crate::b…` or `use crate::{b, …}` in the
//! core, `crate::app::b…` or `super::b…` (from a file directly in `src/app/`, or `super::super::b`
//! one folder down) in the app, or a path through the root's re-exports (`crate::Machine` names
//! `machine`). The sources are read as text: comments (doc comments and their
//! intra-doc links included) and string literals are left out, and so is every `#[cfg(test)]`
//! item (a unit test may load the whole machine, as a dev-dependency may close a circle in a
//! crate graph).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module graph: each module's edges, each to the module it names with one file that names it.
type Graph = BTreeMap<String, BTreeMap<String, String>>;

/// `src` with its comments and the contents of its string and character literals left out
/// (a literal becomes `""`, a character `' '`), lifetimes kept.
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let n = c.len();
    let mut out = String::with_capacity(src.len());
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let at = |k: usize| c.get(k).copied().unwrap_or('\0');
    let mut i = 0;
    while i < n {
        if c[i] == '/' && at(i + 1) == '/' {
            while i < n && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < n {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if (c[i] == 'r' || (matches!(c[i], 'b' | 'c') && at(i + 1) == 'r')) && (i == 0 || !ident(c[i - 1])) && {
            let mut k = if c[i] == 'r' { 1 } else { 2 };
            while at(i + k) == '#' {
                k += 1;
            }
            at(i + k) == '"'
        } {
            // A raw string: r"…", r#"…"#, br"…", cr"…".
            i += if c[i] == 'r' { 1 } else { 2 };
            let mut hashes = 0;
            while c[i] == '#' {
                hashes += 1;
                i += 1;
            }
            i += 1;
            while i < n && !(c[i] == '"' && (1..=hashes).all(|h| c.get(i + h) == Some(&'#'))) {
                i += 1;
            }
            i += 1 + hashes;
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < n && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && (at(i + 1) == '\\' || at(i + 2) == '\'') {
            // A character literal ('x', '\n', '\u{..}'); a lifetime has no closing quote.
            i += 1;
            while i < n && c[i] != '\'' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Index of the `}` closing the `{` at `open`.
fn closing_brace(code: &[u8], open: usize) -> usize {
    let mut depth = 0;
    for (k, &b) in code.iter().enumerate().skip(open) {
        match b {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return k;
                }
            }
            _ => {}
        }
    }
    code.len()
}

/// Stripped code without its `#[cfg(test)]` items, and the names of the modules declared
/// `#[cfg(test)] mod name;` (whose files are test code too).
fn without_tests(code: &str) -> (String, Vec<String>) {
    const MARK: &str = "#[cfg(test)]";
    let bytes = code.as_bytes();
    let (mut out, mut test_mods, mut i) = (String::new(), Vec::new(), 0);
    while let Some(found) = code[i..].find(MARK) {
        let start = i + found;
        out.push_str(&code[i..start]);
        // The item ends at its first `;` or its body's `}`, outside any () or [] of its head.
        let (mut k, mut depth) = (start + MARK.len(), 0i32);
        while k < bytes.len() {
            match bytes[k] {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b'{' | b';' if depth == 0 => break,
                _ => {}
            }
            k += 1;
        }
        if bytes.get(k) == Some(&b';') {
            let head: Vec<&str> = code[start + MARK.len()..k].split_whitespace().collect();
            if let [.., "mod", name] = head.as_slice() {
                test_mods.push((*name).to_string());
            }
            i = k + 1;
        } else {
            i = (closing_brace(bytes, k) + 1).min(bytes.len());
        }
    }
    out.push_str(&code[i..]);
    (out, test_mods)
}

/// Reads an identifier at `i` (after blanks); returns it and the index past it.
fn ident_at(code: &str, i: usize) -> Option<(String, usize)> {
    let rest = &code[i..];
    let skip = rest.len() - rest.trim_start().len();
    let word: String = rest[skip..]
        .chars()
        .take_while(|ch| ch.is_alphanumeric() || *ch == '_')
        .collect();
    (!word.is_empty()).then(|| (word.clone(), i + skip + word.len()))
}

/// The index past `::` at `i` (after blanks), if there is one.
fn colons_at(code: &str, i: usize) -> Option<usize> {
    let rest = &code[i..];
    let skip = rest.len() - rest.trim_start().len();
    rest[skip..].starts_with("::").then_some(i + skip + 2)
}

/// The paths of a path expression or `use` tree that starts at `i` with its first segment
/// already in `prefix`: `a::b`, `a::{b, c::d}` (every branch), each as its segments.
fn expand(code: &str, mut i: usize, mut prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    while let Some(after) = colons_at(code, i) {
        let rest = &code[after..];
        let skip = rest.len() - rest.trim_start().len();
        if rest[skip..].starts_with('{') {
            let open = after + skip;
            let close = closing_brace(code.as_bytes(), open);
            let inner = &code[open + 1..close.min(code.len())];
            // Split the group at its top-level commas.
            let (mut depth, mut from) = (0, 0);
            for (k, b) in inner.bytes().enumerate().chain(std::iter::once((inner.len(), b','))) {
                match b {
                    b'{' => depth += 1,
                    b'}' => depth -= 1,
                    b',' if depth == 0 => {
                        let item = &inner[from..k];
                        if let Some((first, end)) = ident_at(item, 0) {
                            let mut p = prefix.clone();
                            p.push(first);
                            expand(item, end, p, out);
                        }
                        from = k + 1;
                    }
                    _ => {}
                }
            }
            return;
        }
        let Some((seg, end)) = ident_at(code, after) else { break };
        prefix.push(seg);
        i = end;
    }
    out.push(prefix);
}

/// Every path in stripped `code` that starts with `crate`, `super` or `self`, groups expanded.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let bytes = code.as_bytes();
    for start in ["crate", "super", "self"] {
        let mut from = 0;
        while let Some(found) = code[from..].find(start) {
            let at = from + found;
            from = at + start.len();
            let before_ok = at == 0 || !(is_ident(bytes[at - 1]) || bytes[at - 1] == b':');
            let after_ok = bytes.get(from).is_none_or(|b| !is_ident(*b));
            if before_ok && after_ok && colons_at(code, from).is_some() {
                expand(code, from, vec![start.to_string()], &mut out);
            }
        }
    }
    out
}

/// The absolute module path (from the crate's root) a path names, read in module `here`; `None`
/// for a path that leaves the crate.
fn resolve(here: &[String], path: &[String]) -> Option<Vec<String>> {
    let mut at: Vec<String> = here.to_vec();
    let mut rest = path;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            at.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        Some("super") => {
            while rest.first().map(String::as_str) == Some("super") {
                at.pop()?;
                rest = &rest[1..];
            }
        }
        _ => return None,
    }
    at.extend(rest.iter().filter(|s| *s != "self").cloned());
    Some(at)
}

/// The module path of a source file under a crate's `src/`: `x.rs` and `x/mod.rs` are `x`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap_or(file);
    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if let Some(last) = parts.pop() {
        let stem = last.trim_end_matches(".rs");
        if !matches!(stem, "mod" | "lib" | "main") {
            parts.push(stem.to_string());
        }
    }
    parts
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Every `use` tree in stripped `code`, groups expanded, each as its segments (relative ones
/// too: `use planner::Plan;` in a root file names its child module).
fn use_trees(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut from = 0;
    while let Some(found) = code[from..].find("use") {
        let at = from + found;
        from = at + 3;
        let word_start = at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        if word_start
            && bytes.get(from).is_some_and(|b| b.is_ascii_whitespace())
            && let Some((first, end)) = ident_at(code, from)
        {
            expand(code, end, vec![first], &mut out);
        }
    }
    out
}

/// The graph of the modules directly inside module `root` (a path from the crate's root, empty
/// for the crate itself) of the crate whose sources are in `src`; the root's own file is not one
/// of them, and a path through one of its re-exports counts as naming the module re-exported.
fn module_graph(src: &Path, root: &[&str]) -> Graph {
    let root: Vec<String> = root.iter().map(|s| s.to_string()).collect();
    let files = rust_files(&src.join(root.iter().collect::<PathBuf>()));
    let stripped: Vec<(Vec<String>, String, Vec<String>)> = files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let (code, test_mods) = without_tests(&strip(&text));
            (module_of(src, f), code, test_mods)
        })
        .collect();
    let modules: BTreeSet<String> = stripped
        .iter()
        .filter(|(m, _, _)| m.len() > root.len())
        .map(|(m, _, _)| m[root.len()].clone())
        .collect();
    // The root file's re-exports: item name → the module it comes from.
    let mut reexports: BTreeMap<String, String> = BTreeMap::new();
    for (_, code, _) in stripped.iter().filter(|(m, _, _)| *m == root) {
        for tree in use_trees(code) {
            let absolute = match tree[0].as_str() {
                "crate" | "super" | "self" => resolve(&root, &tree),
                _ => Some(root.iter().chain(&tree).cloned().collect()),
            };
            if let Some(p) = absolute.filter(|p| p.len() > root.len() + 1 && p.starts_with(&root))
                && modules.contains(&p[root.len()])
                && let Some(last) = p.last()
            {
                reexports.insert(last.clone(), p[root.len()].clone());
            }
        }
    }
    // Files of `#[cfg(test)] mod name;` are test code.
    let tests: BTreeSet<Vec<String>> = stripped
        .iter()
        .flat_map(|(m, _, t)| {
            t.iter().map(move |name| {
                let mut p = m.clone();
                p.push(name.clone());
                p
            })
        })
        .collect();
    let mut graph = Graph::new();
    for ((module, code, _), file) in stripped.iter().zip(&files) {
        if module.len() <= root.len() || tests.iter().any(|t| module.starts_with(t)) {
            continue;
        }
        let from = module[root.len()].clone();
        graph.entry(from.clone()).or_default();
        for p in paths(code) {
            let Some(target) = resolve(module, &p).filter(|t| t.len() > root.len() && t.starts_with(&root)) else {
                continue;
            };
            let name = &target[root.len()];
            let Some(to) = modules.get(name).or_else(|| reexports.get(name)) else {
                continue;
            };
            if *to != from {
                let shown = file.strip_prefix(src).unwrap_or(file).display().to_string();
                graph
                    .entry(from.clone())
                    .or_default()
                    .entry(to.clone())
                    .or_insert(shown);
            }
        }
    }
    graph
}

/// The graph's circles: every strongly connected set of more than one module (Tarjan), each as
/// one cycle through it `a -> b -> … -> a`, with the file behind each edge.
fn circles(graph: &Graph) -> Vec<String> {
    struct Tarjan<'a> {
        graph: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        sets: Vec<Vec<&'a str>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a str) {
            let i = self.index.len();
            self.index.insert(v, i);
            self.low.insert(v, i);
            self.stack.push(v);
            for w in self.graph.get(v).into_iter().flat_map(|e| e.keys()) {
                let w = w.as_str();
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if self.stack.contains(&w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut set = Vec::new();
                while let Some(w) = self.stack.pop() {
                    set.push(w);
                    if w == v {
                        break;
                    }
                }
                if set.len() > 1 {
                    set.sort();
                    self.sets.push(set);
                }
            }
        }
    }
    let mut t = Tarjan {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        sets: Vec::new(),
    };
    let mut nodes: BTreeSet<&str> = graph.keys().map(String::as_str).collect();
    nodes.extend(graph.values().flat_map(|e| e.keys().map(String::as_str)));
    for v in nodes {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.sets
        .iter()
        .map(|set| {
            // A shortest way back to the set's first module, by breadth-first search inside it.
            let start = set[0];
            let mut from: BTreeMap<&str, &str> = BTreeMap::new();
            let mut queue = std::collections::VecDeque::from([start]);
            'search: while let Some(v) = queue.pop_front() {
                for w in graph[v].keys().map(String::as_str).filter(|w| set.contains(w)) {
                    if w == start {
                        from.insert(start, v);
                        break 'search;
                    }
                    if !from.contains_key(w) {
                        from.insert(w, v);
                        queue.push_back(w);
                    }
                }
            }
            let mut cycle = vec![start];
            let mut v = from[start];
            while v != start {
                cycle.push(v);
                v = from[v];
            }
            cycle.push(start);
            cycle.reverse();
            let steps: Vec<String> = cycle
                .windows(2)
                .map(|w| format!("{} -> {} ({})", w[0], w[1], graph[w[0]][w[1]]))
                .collect();
            format!("circle through {{{}}}: {}", set.join(", "), steps.join(", "))
        })
        .collect()
}

fn core_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn workspace_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../src")
}

#[test]
fn the_cores_top_level_modules_have_no_circle() {
    let g = module_graph(&core_src(), &[]);
    // The reader sees the modules and their edges, not nothing.
    for (a, b) in [("planner", "topp"), ("fences", "collision"), ("machine", "hydraulics")] {
        assert!(
            g.get(a).is_some_and(|e| e.contains_key(b)),
            "{a} -> {b} missing from {g:#?}"
        );
    }
    let found = circles(&g);
    assert!(found.is_empty(), "the core's modules:\n{}", found.join("\n"));
}

#[test]
fn the_apps_modules_have_no_circle() {
    let g = module_graph(&workspace_src(), &["app"]);
    assert!(g.len() > 10, "the app's modules were not found: {g:#?}");
    assert!(g["ui"].contains_key("planning"), "{:#?}", g["ui"]);
    let found = circles(&g);
    assert!(found.is_empty(), "the app's modules (src/app/):\n{}", found.join("\n"));
}

/// A graph from (module, module it uses) pairs.
fn hand_made(edges: &[(&str, &str)]) -> Graph {
    let mut g = Graph::new();
    for (a, b) in edges {
        g.entry(a.to_string())
            .or_default()
            .insert(b.to_string(), format!("{a}.rs"));
        g.entry(b.to_string()).or_default();
    }
    g
}

#[test]
fn the_check_finds_a_circle_and_passes_a_layered_graph() {
    let layered = hand_made(&[
        ("planner", "machine"),
        ("planner", "topp"),
        ("topp", "machine"),
        ("route", "planner"),
    ]);
    assert!(circles(&layered).is_empty());
    let circled = hand_made(&[
        ("planner", "machine"),
        ("machine", "fences"),
        ("fences", "planner"),
        ("route", "planner"),
        ("a", "b"),
        ("b", "a"),
    ]);
    let found = circles(&circled);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(
        found.contains(&"circle through {a, b}: a -> b (a.rs), b -> a (b.rs)".to_string()),
        "{found:?}"
    );
    assert!(
        found.contains(
            &"circle through {fences, machine, planner}: fences -> planner (fences.rs), planner -> machine \
              (planner.rs), machine -> fences (machine.rs)"
                .to_string()
        ),
        "{found:?}"
    );
}

#[test]
fn the_reader_takes_paths_from_code_only() {
    let src = r##"
        use crate::{alpha::X, beta, gamma::{self, Y}};
        use super::delta::Z;
        // crate::in_comment
        /* crate::in_block /* nested */ crate::still_in_block */
        /// [`crate::in_doc`]
        const S: &str = "crate::in_string";
        const R: &str = r#"crate::in_raw "quoted" string"#;
        fn f<'a>(c: char) -> bool { c == '"' || crate::epsilon::g() }
        #[cfg(test)]
        mod tests { use crate::in_tests; }
        #[cfg(test)]
        mod more_tests;
        #[cfg(test)]
        const T: [f64; 2] = crate::in_test_const::T;
        fn h() { self::own(); }
    "##;
    let (code, test_mods) = without_tests(&strip(src));
    assert_eq!(test_mods, ["more_tests"]);
    let here = vec!["app".to_string(), "theta".to_string()];
    let mut named: Vec<String> = paths(&code)
        .iter()
        .filter_map(|p| resolve(&here, p))
        .map(|p| p.join("::"))
        .collect();
    named.sort();
    assert_eq!(
        named,
        [
            "alpha::X",
            "app::delta::Z",
            "app::theta::own",
            "beta",
            "epsilon::g",
            "gamma",
            "gamma::Y"
        ]
    );
}

#[test]
fn a_circle_through_a_root_reexport_in_files_is_found() {
    let src = Path::new(env!("CARGO_TARGET_TMPDIR")).join("module_graph_case/src");
    let _ = std::fs::remove_dir_all(&src);
    let files = [
        ("lib.rs", "pub mod a;\npub mod b;\npub mod c;\npub use b::Thing;\n"),
        ("a.rs", "use crate::Thing;\npub struct X;\n"),
        ("b/mod.rs", "mod inner;\npub struct Thing;\n"),
        ("b/inner.rs", "use super::super::a::X;\n"),
        ("c.rs", "use crate::b;\n#[cfg(test)]\nmod tests;\n"),
        ("c/tests.rs", "use crate::c;\nuse crate::a;\n"),
    ];
    for (name, text) in files {
        let path = src.join(name);
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("a temporary folder");
        std::fs::write(&path, text).expect("a temporary file");
    }
    let g = module_graph(&src, &[]);
    assert_eq!(g["c"].keys().collect::<Vec<_>>(), ["b"], "{g:#?}");
    assert_eq!(
        circles(&g),
        ["circle through {a, b}: a -> b (a.rs), b -> a (b/inner.rs)"],
        "{g:#?}"
    );
}
