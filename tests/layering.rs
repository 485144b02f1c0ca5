#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The crate's layers (docs/architecture.md): core → formats → stages → pipeline → render → app → cli.
//! Reads every `use` item and every `crate::`/`super::` path of `src/` (test modules
//! excluded) and fails naming the file and line of each reference that breaks a rule:
//!
//! - a module uses no module of a higher layer;
//! - `io/` and `render/` use no stage module (`infer`, `align`, `layout`, `edit`, `eval`,
//!   `pipeline`);
//! - `infer/`, `align/` and `layout/` use nothing from `io/`;
//! - no import circle: neither between the top-level modules nor between sibling modules
//!   anywhere below them (a module and its own parent are one unit, not a circle).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use syn::visit::Visit;

/// Top-level modules by layer, lowest first. A module may use its own layer and lower.
const LAYERS: &[(&str, &[&str])] = &[
    ("core", &["geom", "model", "error"]),
    ("formats", &["io"]),
    ("stages", &["synth", "infer", "align", "layout", "edit"]),
    ("pipeline", &["pipeline", "eval"]),
    ("render", &["render"]),
    ("app", &["app"]),
    ("cli", &["cli", "main", "commands"]),
];

const STAGES: &[&str] = &["infer", "align", "layout", "edit", "eval", "pipeline"];

/// One reference from a file to a module: the file, its line, the module path it names.
#[derive(Clone, Debug)]
struct Reference {
    file: PathBuf,
    line: usize,
    from: Vec<String>,
    to: Vec<String>,
}

impl Reference {
    fn describe(&self) -> String {
        format!(
            "{}:{}: `{}` uses `crate::{}`",
            self.file.display(),
            self.line,
            self.from.join("::"),
            self.to.join("::")
        )
    }
}

/// The module path of a source file: `src/io/session.rs` → `[io, session]`,
/// `src/io/structured3d/mod.rs` → `[io, structured3d]`, `src/lib.rs` → `[]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let relative = file.strip_prefix(src).unwrap_or(file);
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Collects the module paths a file names, with their lines.
struct Collector<'a> {
    /// The module the file is (for `self::`/`super::`).
    module: &'a [String],
    found: Vec<(usize, Vec<String>)>,
}

impl Collector<'_> {
    /// Resolves a path's leading segments to an absolute path below `crate`, when it
    /// starts at `crate`, `super` or `self`.
    fn absolute(&self, segments: &[String]) -> Option<Vec<String>> {
        let first = segments.first()?;
        let mut base: Vec<String> = match first.as_str() {
            "crate" => Vec::new(),
            "self" | "super" => {
                // `super` of `a/b.rs` and of `a/b/mod.rs` is `a`.
                let mut base = self.module.to_vec();
                if first == "super" {
                    base.pop();
                }
                base
            }
            _ => return None,
        };
        let mut rest = &segments[1..];
        while rest.first().is_some_and(|s| s == "super") {
            base.pop();
            rest = &rest[1..];
        }
        base.extend(rest.iter().cloned());
        Some(base)
    }

    fn record(&mut self, line: usize, segments: Vec<String>) {
        if let Some(path) = self.absolute(&segments) {
            self.found.push((line, path));
        }
    }
}

fn use_tree_paths(tree: &syn::UseTree, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            use_tree_paths(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let mut path = prefix.clone();
            if n.ident != "self" {
                path.push(n.ident.to_string());
            }
            out.push(path);
        }
        syn::UseTree::Rename(r) => {
            let mut path = prefix.clone();
            path.push(r.ident.to_string());
            out.push(path);
        }
        syn::UseTree::Glob(_) => out.push(prefix.clone()),
        syn::UseTree::Group(g) => {
            for item in &g.items {
                use_tree_paths(item, prefix, out);
            }
        }
    }
}

fn is_cfg_test(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("cfg")
            && a.parse_args::<syn::Meta>()
                .is_ok_and(|m| m.path().is_ident("test"))
    })
}

impl<'ast> Visit<'ast> for Collector<'_> {
    fn visit_item_mod(&mut self, item: &'ast syn::ItemMod) {
        if !is_cfg_test(&item.attrs) {
            syn::visit::visit_item_mod(self, item);
        }
    }

    fn visit_item_fn(&mut self, item: &'ast syn::ItemFn) {
        if !is_cfg_test(&item.attrs) {
            syn::visit::visit_item_fn(self, item);
        }
    }

    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        let line = item.use_token.span.start().line;
        let mut paths = Vec::new();
        use_tree_paths(&item.tree, &mut Vec::new(), &mut paths);
        for path in paths {
            self.record(line, path);
        }
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        let segments: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
        if let Some(first) = path.segments.first() {
            self.record(first.ident.span().start().line, segments);
        }
        syn::visit::visit_path(self, path);
    }
}

/// Every reference of `src/` to a module of the crate, cut to the longest prefix that is
/// a module (a file, or `error` and the like at the root).
fn references(src: &Path) -> Vec<Reference> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_path(src, f)).collect();
    let mut out = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let syntax = syn::parse_file(&text)
            .unwrap_or_else(|e| panic!("{}: does not parse: {e}", file.display()));
        let module = module_path(src, file);
        let mut collector = Collector {
            module: &module,
            found: Vec::new(),
        };
        collector.visit_file(&syntax);
        for (line, path) in collector.found {
            // Longest prefix that is a module file; items at the root (Error, Result) and
            // paths into a module's items cut to that module.
            let mut to = path.clone();
            while !to.is_empty() && !modules.contains(&to) {
                to.pop();
            }
            if to.is_empty() {
                // The crate root: `crate::Error`, `crate::Result` (defined in `error`).
                to = vec!["error".to_string()];
            }
            out.push(Reference {
                file: file.clone(),
                line,
                from: module.clone(),
                to,
            });
        }
    }
    out
}

fn layer_of(top: &str) -> usize {
    LAYERS
        .iter()
        .position(|(_, members)| members.contains(&top))
        .unwrap_or_else(|| panic!("top-level module `{top}` is in no layer of tests/layering.rs"))
}

/// The rule a reference breaks, if any (not counting circles).
fn broken_rule(r: &Reference) -> Option<String> {
    let (Some(from), Some(to)) = (r.from.first(), r.to.first()) else {
        return None; // lib.rs itself declares and re-exports.
    };
    if from == to {
        return None;
    }
    let (from_layer, to_layer) = (layer_of(from), layer_of(to));
    if to_layer > from_layer {
        return Some(format!(
            "{}: layer `{}` may not use layer `{}`",
            r.describe(),
            LAYERS[from_layer].0,
            LAYERS[to_layer].0
        ));
    }
    if (from == "io" || from == "render") && STAGES.contains(&to.as_str()) {
        return Some(format!(
            "{}: `{from}` may not use a stage module",
            r.describe()
        ));
    }
    if ["infer", "align", "layout"].contains(&from.as_str()) && to == "io" {
        return Some(format!("{}: `{from}` may not use `io`", r.describe()));
    }
    None
}

/// Edges between siblings: a reference from `a::b::x` to `a::c::y` is an edge `b → c`
/// under `a`; a module's references to its own ancestors or descendants are no edge.
fn sibling_edges(refs: &[Reference]) -> BTreeMap<(Vec<String>, Vec<String>), Vec<&Reference>> {
    let mut edges: BTreeMap<(Vec<String>, Vec<String>), Vec<&Reference>> = BTreeMap::new();
    for r in refs {
        let common = r.from.iter().zip(&r.to).take_while(|(a, b)| a == b).count();
        if common == r.from.len() || common == r.to.len() {
            continue;
        }
        let a = r.from[..=common].to_vec();
        let b = r.to[..=common].to_vec();
        edges.entry((a, b)).or_default().push(r);
    }
    edges
}

/// Every circle of the sibling graph, as the list of its edges' first references.
fn circles(refs: &[Reference]) -> Vec<Vec<String>> {
    let edges = sibling_edges(refs);
    let mut next: BTreeMap<&Vec<String>, Vec<&Vec<String>>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
    }
    // Depth-first search for back edges; each found circle is reported once.
    let mut found: BTreeSet<Vec<Vec<String>>> = BTreeSet::new();
    let nodes: Vec<&Vec<String>> = next.keys().copied().collect();
    for start in nodes {
        let mut stack: Vec<(&Vec<String>, usize)> = vec![(start, 0)];
        let mut on_path: Vec<&Vec<String>> = vec![start];
        while let Some((node, index)) = stack.pop() {
            let children = next.get(node).cloned().unwrap_or_default();
            if index < children.len() {
                stack.push((node, index + 1));
                let child = children[index];
                if child == start {
                    let mut circle: Vec<Vec<String>> =
                        on_path.iter().map(|n| (*n).clone()).collect();
                    let min = circle
                        .iter()
                        .enumerate()
                        .min_by(|a, b| a.1.cmp(b.1))
                        .map(|(i, _)| i)
                        .unwrap_or(0);
                    circle.rotate_left(min);
                    found.insert(circle);
                } else if !on_path.contains(&child) && child > start {
                    stack.push((child, 0));
                    on_path.push(child);
                }
            } else {
                on_path.pop();
            }
        }
    }
    found
        .into_iter()
        .map(|circle| {
            (0..circle.len())
                .map(|i| {
                    let key = (circle[i].clone(), circle[(i + 1) % circle.len()].clone());
                    edges[&key][0].describe()
                })
                .collect()
        })
        .collect()
}

fn check(src: &Path) -> Vec<String> {
    let refs = references(src);
    let mut problems: Vec<String> = refs.iter().filter_map(broken_rule).collect();
    for circle in circles(&refs) {
        problems.push(format!("import circle:\n    {}", circle.join("\n    ")));
    }
    problems
}

#[test]
fn the_source_keeps_to_its_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let problems = check(&src);
    assert!(
        problems.is_empty(),
        "{} layering problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// The checker itself: a forbidden `use`, a circle and an allowed `use` in a small tree.
#[test]
fn the_checker_names_each_broken_rule() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    let write = |path: &str, text: &str| {
        let path = src.join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write("lib.rs", "pub mod geom;\npub mod io;\npub mod align;\n");
    write("geom/mod.rs", "pub mod a;\npub mod b;\n");
    write("geom/a.rs", "use super::b::B;\npub struct A;\n");
    write(
        "geom/b.rs",
        "pub struct B;\nfn f() -> crate::geom::a::A { super::a::A }\n",
    );
    write(
        "io/mod.rs",
        "use crate::geom::a::A;\n\nuse crate::align::Solver;\n",
    );
    write(
        "align/mod.rs",
        "pub struct Solver;\n#[cfg(test)]\nmod tests {\n    use crate::io::Anything;\n}\n",
    );
    let problems = check(src);
    assert_eq!(problems.len(), 2, "{problems:#?}");
    assert!(
        problems[0].contains("io/mod.rs:3: `io` uses `crate::align`")
            && problems[0].contains("may not use layer `stages`"),
        "{}",
        problems[0]
    );
    assert!(
        problems[1].contains("import circle")
            && problems[1].contains("geom/a.rs:1: `geom::a` uses `crate::geom::b`")
            && problems[1].contains("geom/b.rs:2: `geom::b` uses `crate::geom::a`"),
        "{}",
        problems[1]
    );
}
