//! The source's shape, checked: no import circles between sibling modules of any crate, no
//! function over 80 lines outside tests, no file over 600 lines. Parsed with `syn`, so a brace in
//! a string or a doc comment cannot fool it.
//!
//! **Import circles.** Every path a file names (`use` trees and the paths in its code) that
//! starts at `crate`, `self`, `super` or a child module is resolved to the module that defines
//! it, following the `use` aliases of the modules on the way (`crate::Frame` is wherever the root
//! re-exports it from). An edge between two modules is lifted to the two siblings under their
//! common parent (`prepare::textures` → `renderer` is `prepare` → `renderer`); a child naming its
//! ancestor, or a parent its descendant, is not an edge, as in wgpu-hal, where children use what
//! `mod.rs` shares. The siblings of each parent must then form no cycle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use syn::spanned::Spanned;
use syn::visit::Visit;

const MAX_FILE_LINES: usize = 600;
const MAX_FN_LINES: usize = 80;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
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

/// The source trees of the workspace: each crate's `src/`, with the root package's.
fn crate_sources() -> Vec<PathBuf> {
    let ws = workspace();
    let mut roots = vec![ws.join("src")];
    let mut crates: Vec<_> = std::fs::read_dir(ws.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .collect();
    crates.sort();
    roots.extend(crates.into_iter().filter(|p| p.is_dir()));
    roots
}

fn parse(path: &Path) -> syn::File {
    let text = std::fs::read_to_string(path).unwrap();
    syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Whether `tokens` name the `test` cfg (an identifier, so `feature = "testing"` does not).
fn names_test(tokens: proc_macro2::TokenStream) -> bool {
    tokens.into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == "test",
        proc_macro2::TokenTree::Group(g) => names_test(g.stream()),
        _ => false,
    })
}

/// `#[test]`, or a `#[cfg(…)]` that names `test`.
fn is_test_attr(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("test")
            || (a.path().is_ident("cfg") && a.meta.require_list().is_ok_and(|l| names_test(l.tokens.clone())))
    })
}

// ------------------------------------------------------------------------------------------------
// Functions and files

/// Functions longer than [`MAX_FN_LINES`], outside `#[test]`s and `#[cfg(test)]` modules.
#[derive(Default)]
struct LongFns {
    found: Vec<(String, usize)>,
}

impl LongFns {
    fn check(&mut self, name: &syn::Ident, span: proc_macro2::Span) {
        let lines = span.end().line - span.start().line + 1;
        if lines > MAX_FN_LINES {
            self.found.push((format!("{name} (line {})", span.start().line), lines));
        }
    }
}

impl<'a> Visit<'a> for LongFns {
    fn visit_item_mod(&mut self, m: &'a syn::ItemMod) {
        if !is_test_attr(&m.attrs) {
            syn::visit::visit_item_mod(self, m);
        }
    }
    fn visit_item_fn(&mut self, f: &'a syn::ItemFn) {
        if !is_test_attr(&f.attrs) {
            self.check(&f.sig.ident, f.span());
            syn::visit::visit_item_fn(self, f);
        }
    }
    fn visit_impl_item_fn(&mut self, f: &'a syn::ImplItemFn) {
        if !is_test_attr(&f.attrs) {
            self.check(&f.sig.ident, f.span());
            syn::visit::visit_impl_item_fn(self, f);
        }
    }
    fn visit_trait_item_fn(&mut self, f: &'a syn::TraitItemFn) {
        if f.default.is_some() {
            self.check(&f.sig.ident, f.span());
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

#[test]
fn no_function_over_80_lines_outside_tests() {
    let ws = workspace();
    let mut files: Vec<PathBuf> = crate_sources().iter().flat_map(|r| rust_files(r)).collect();
    files.extend(rust_files(&ws.join("examples")));
    files.push(ws.join("build.rs"));
    let mut long = Vec::new();
    for f in &files {
        let mut v = LongFns::default();
        v.visit_file(&parse(f));
        for (name, lines) in v.found {
            long.push(format!(
                "{}: {name}: {lines} lines",
                f.strip_prefix(&ws).unwrap().display()
            ));
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn no_file_over_600_lines() {
    let ws = workspace();
    let dirs = ["src", "crates", "tests", "examples", "benches"].map(|d| ws.join(d));
    let mut long = Vec::new();
    for f in dirs.iter().flat_map(|d| rust_files(d)) {
        let lines = std::fs::read_to_string(&f).unwrap().lines().count();
        if lines > MAX_FILE_LINES {
            long.push(format!("{}: {lines} lines", f.strip_prefix(&ws).unwrap().display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

// ------------------------------------------------------------------------------------------------
// Import circles

type ModPath = Vec<String>;

/// One crate's modules: the paths each file names, and each module's `use` aliases.
struct Crate {
    /// Module → the paths it names, already absolute (from the crate root).
    names: BTreeMap<ModPath, Vec<ModPath>>,
    /// Module → alias → the absolute path it stands for.
    aliases: BTreeMap<ModPath, BTreeMap<String, ModPath>>,
}

/// The module a file under `src` defines: `lib.rs` is the root, `a/mod.rs` and `a.rs` are `a`.
fn module_of(src: &Path, file: &Path) -> ModPath {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: ModPath = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

/// The paths a file names and the aliases its `use` items make, relative to where they stand.
#[derive(Default)]
struct Names {
    paths: Vec<ModPath>,
    aliases: Vec<(String, ModPath)>,
}

fn use_tree(prefix: &mut ModPath, tree: &syn::UseTree, out: &mut Names) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            use_tree(prefix, &p.tree, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let mut full = prefix.clone();
            if n.ident != "self" {
                full.push(n.ident.to_string());
            }
            out.aliases
                .push((full.last().cloned().unwrap_or_default(), full.clone()));
            out.paths.push(full);
        }
        syn::UseTree::Rename(r) => {
            let mut full = prefix.clone();
            full.push(r.ident.to_string());
            out.aliases.push((r.rename.to_string(), full.clone()));
            out.paths.push(full);
        }
        syn::UseTree::Glob(_) => out.paths.push(prefix.clone()),
        syn::UseTree::Group(g) => g.items.iter().for_each(|t| use_tree(prefix, t, out)),
    }
}

impl<'a> Visit<'a> for Names {
    fn visit_item_mod(&mut self, m: &'a syn::ItemMod) {
        if !is_test_attr(&m.attrs) {
            syn::visit::visit_item_mod(self, m);
        }
    }
    fn visit_item_fn(&mut self, f: &'a syn::ItemFn) {
        if !is_test_attr(&f.attrs) {
            syn::visit::visit_item_fn(self, f);
        }
    }
    fn visit_item_use(&mut self, u: &'a syn::ItemUse) {
        use_tree(&mut Vec::new(), &u.tree, self);
    }
    fn visit_path(&mut self, p: &'a syn::Path) {
        self.paths
            .push(p.segments.iter().map(|s| s.ident.to_string()).collect());
        syn::visit::visit_path(self, p);
    }
}

/// `path` as written in module `at`, made absolute; `None` for another crate's or a local name.
fn absolute(at: &ModPath, path: &ModPath, modules: &BTreeSet<ModPath>) -> Option<ModPath> {
    let (first, rest) = path.split_first()?;
    let mut base = match first.as_str() {
        "crate" => Vec::new(),
        "self" => at.clone(),
        "super" => at[..at.len().saturating_sub(1)].to_vec(),
        child => {
            let mut c = at.clone();
            c.push(child.to_owned());
            if !modules.contains(&c) {
                return None;
            }
            return Some(c.into_iter().chain(rest.iter().cloned()).collect());
        }
    };
    let mut rest = rest;
    while let Some(("super", r)) = rest.split_first().map(|(s, r)| (s.as_str(), r)) {
        base.pop();
        rest = r;
    }
    Some(base.into_iter().chain(rest.iter().cloned()).collect())
}

fn load_crate(src: &Path) -> Crate {
    let files = rust_files(src);
    let modules: BTreeSet<ModPath> = files.iter().map(|f| module_of(src, f)).collect();
    let mut names = BTreeMap::new();
    let mut aliases = BTreeMap::new();
    for f in &files {
        let at = module_of(src, f);
        let mut n = Names::default();
        n.visit_file(&parse(f));
        let abs: Vec<_> = n.paths.iter().filter_map(|p| absolute(&at, p, &modules)).collect();
        let al: BTreeMap<_, _> = n
            .aliases
            .iter()
            .filter_map(|(k, p)| Some((k.clone(), absolute(&at, p, &modules)?)))
            .collect();
        names.insert(at.clone(), abs);
        aliases.insert(at, al);
    }
    Crate { names, aliases }
}

impl Crate {
    /// The module that defines what `path` names, following aliases.
    fn resolve(&self, path: &ModPath) -> ModPath {
        let mut path = path.clone();
        for _ in 0..16 {
            let module_len = (0..=path.len())
                .rev()
                .find(|&n| self.names.contains_key(&path[..n]))
                .unwrap_or(0);
            let module = path[..module_len].to_vec();
            let Some(next) = path.get(module_len) else {
                return module;
            };
            match self.aliases.get(&module).and_then(|a| a.get(next)) {
                Some(target) if target != &path[..=module_len] => {
                    path = target.iter().chain(&path[module_len + 1..]).cloned().collect();
                }
                _ => return module,
            }
        }
        path
    }

    /// Edges between siblings: (parent, from, to), each child named by its own segment.
    fn sibling_edges(&self) -> BTreeSet<(ModPath, String, String)> {
        let mut edges = BTreeSet::new();
        for (from, paths) in &self.names {
            for p in paths {
                let to = self.resolve(p);
                let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
                if common < from.len() && common < to.len() {
                    if std::env::var_os("STRUCTURE_EDGES").is_some() {
                        eprintln!("{} -> {} ({})", from.join("::"), to.join("::"), p.join("::"));
                    }
                    edges.insert((from[..common].to_vec(), from[common].clone(), to[common].clone()));
                }
            }
        }
        edges
    }
}

/// The cycles among one parent's children (strongly connected components over one node).
fn cycles(edges: &BTreeSet<(String, String)>) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = edges.iter().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &String| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for (a, b) in edges {
                if *a == n && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&String, BTreeSet<String>> = nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut out: Vec<Vec<String>> = Vec::new();
    for n in &nodes {
        let scc: Vec<String> = nodes
            .iter()
            .filter(|m| reaches[*n].contains(**m) && reaches[*m].contains(*n))
            .map(|m| (*m).clone())
            .collect();
        if scc.len() > 1 && !out.contains(&scc) {
            out.push(scc);
        }
    }
    out
}

/// Each crate's import circles, named `crate: parent: a ↔ b ↔ …`.
fn import_circles() -> Vec<String> {
    let ws = workspace();
    let mut found = Vec::new();
    for src in crate_sources() {
        let krate = load_crate(&src);
        let mut by_parent: BTreeMap<ModPath, BTreeSet<(String, String)>> = BTreeMap::new();
        for (parent, a, b) in krate.sibling_edges() {
            by_parent.entry(parent).or_default().insert((a, b));
        }
        for (parent, edges) in by_parent {
            for c in cycles(&edges) {
                let name = src.parent().unwrap().strip_prefix(&ws).unwrap().display().to_string();
                found.push(format!(
                    "{}: crate::{}: {}",
                    if name.is_empty() { "." } else { &name },
                    parent.join("::"),
                    c.join(" ↔ ")
                ));
            }
        }
    }
    found
}

#[test]
fn no_import_circles() {
    let found = import_circles();
    assert!(
        found.is_empty(),
        "import circles between sibling modules:\n{}",
        found.join("\n")
    );
}

/// The checker itself finds a circle it is shown, and an alias's real home.
#[test]
fn the_circle_check_sees_circles() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a; mod b; mod c; pub use c::Shared;").unwrap();
    std::fs::write(src.join("a/mod.rs"), "mod x; mod y; fn f() { crate::b::g(); }").unwrap();
    std::fs::write(src.join("a/x.rs"), "use super::y::Y; use super::Z;").unwrap();
    std::fs::write(src.join("a/y.rs"), "pub struct Y; fn f() -> crate::Shared { todo!() }").unwrap();
    std::fs::write(src.join("b.rs"), "pub fn g() {}").unwrap();
    std::fs::write(src.join("c.rs"), "pub struct Shared; use crate::a::Thing;").unwrap();
    let krate = load_crate(src);
    let edges = krate.sibling_edges();
    let e = |p: &[&str], a: &str, b: &str| {
        (
            p.iter().map(|s| s.to_string()).collect::<ModPath>(),
            a.to_owned(),
            b.to_owned(),
        )
    };
    assert!(edges.contains(&e(&[], "a", "b")), "{edges:?}");
    assert!(edges.contains(&e(&["a"], "x", "y")), "{edges:?}");
    // `crate::Shared` is c's (through the root's re-export): a → c, and c → a, a circle.
    assert!(edges.contains(&e(&[], "a", "c")), "{edges:?}");
    assert!(edges.contains(&e(&[], "c", "a")), "{edges:?}");
    let root: BTreeSet<_> = edges
        .iter()
        .filter(|(p, _, _)| p.is_empty())
        .map(|(_, a, b)| (a.clone(), b.clone()))
        .collect();
    assert_eq!(cycles(&root), vec![vec!["a".to_owned(), "c".to_owned()]]);
}

/// `cfg(test)` (alone or inside `all`/`any`) marks test code; `feature = "testing"` does not.
#[test]
fn only_the_test_cfg_marks_test_code() {
    let f: syn::File = syn::parse_str(
        "#[cfg(feature = \"testing\")] fn tooling() {} #[cfg(all(test, unix))] fn a_test() {} #[test] fn b() {}",
    )
    .unwrap();
    let marked: Vec<bool> = f
        .items
        .iter()
        .map(|i| match i {
            syn::Item::Fn(f) => is_test_attr(&f.attrs),
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(marked, [false, true, true]);
}
