//! The import graph of one crate and its circles.
//!
//! The nodes are files. A path written in file A that names an item of the crate
//! gives the edge A → B, where B is the file that defines the item: `use` trees (in
//! function bodies too) and path expressions starting with `crate`, `self`, `super`,
//! a child module or a name a `use` brought in. A name that a module only imports
//! (`pub use live::LiveWeb` in `web/mod.rs`) is followed to where it is defined, so
//! a re-exporting `mod.rs` is not a hub of false circles; the re-export itself is an
//! edge of the re-exporting file. A name that cannot be found (a macro's output, an
//! enum variant through a glob) counts as the module's own file. Edges between a
//! module and its children count like any other: `web/mod.rs` calling
//! `live::watch` while `live.rs` uses `super::WebFlags` defined in `web/mod.rs` is a
//! circle of two files. Declaring `mod x;` is not an edge.
//!
//! A circle is a strongly connected component of more than one file, reported with
//! every edge inside it and the lines that make it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::tree::Crate;

/// How deep re-exports and `use` aliases are followed before giving up.
const MAX_HOPS: usize = 16;

/// One edge: file `from` names an item of file `to` at `line`, as `path`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub line: usize,
    pub path: String,
}

/// One circle: its files (indices into `Crate::files`, sorted) and the edges
/// between them.
#[derive(Debug, Clone)]
pub struct Circle {
    pub files: Vec<usize>,
    pub edges: Vec<Edge>,
}

/// Every edge between two different files of the crate, in the order written.
pub fn edges(krate: &Crate) -> Vec<Edge> {
    let mut out = Vec::new();
    for r in &krate.refs {
        let Some(abs) = absolute(krate, r.module, &r.path, WRITTEN, 0) else {
            continue;
        };
        let Some(target) = defining_module(krate, &abs, 0) else {
            continue;
        };
        let to = krate.modules[target].file;
        if to != r.file {
            out.push(Edge {
                from: r.file,
                to,
                line: r.line,
                path: r.path.join("::"),
            });
        }
    }
    out
}

/// How a path's first name is looked up.
#[derive(Clone, Copy)]
struct Lookup {
    /// Among the `use`s in function bodies too (a path written in the module).
    local: bool,
    /// Among the names glob imports bring (not while resolving a glob's own path).
    globs: bool,
}

const WRITTEN: Lookup = Lookup {
    local: true,
    globs: true,
};
const IMPORTED: Lookup = Lookup {
    local: false,
    globs: true,
};
const GLOB: Lookup = Lookup {
    local: false,
    globs: false,
};

/// The path from the crate root that `path`, written in module `m`, stands for;
/// `None` when it leaves the crate (`std::…`, another crate, a local type).
fn absolute(
    krate: &Crate,
    m: usize,
    path: &[String],
    lookup: Lookup,
    hops: usize,
) -> Option<Vec<String>> {
    let (first, rest) = path.split_first()?;
    let module = &krate.modules[m];
    let mut base = match first.as_str() {
        "crate" => Vec::new(),
        "self" => module.path.clone(),
        "super" => {
            let mut at = module.parent?;
            let mut rest = rest;
            while rest.first().map(String::as_str) == Some("super") {
                at = krate.modules[at].parent?;
                rest = &rest[1..];
            }
            let mut abs = krate.modules[at].path.clone();
            abs.extend(rest.iter().cloned());
            return Some(abs);
        }
        name if module.children.contains_key(name) => {
            let mut abs = module.path.clone();
            abs.push(name.to_owned());
            abs
        }
        _ if hops >= MAX_HOPS => return None,
        name => {
            let imports = module.imports.iter();
            let locals = module.local_imports.iter().filter(|_| lookup.local);
            match imports.chain(locals).find(|i| i.name == name) {
                Some(import) => absolute(krate, m, &import.path, IMPORTED, hops + 1)?,
                None if lookup.globs => through_glob(krate, m, name, hops)?,
                None => return None,
            }
        }
    };
    base.extend(rest.iter().cloned());
    Some(base)
}

/// The absolute path of `name` brought into module `m` by one of its glob imports
/// (`use super::*;` then `sibling::f()`), if one brings it.
fn through_glob(krate: &Crate, m: usize, name: &str, hops: usize) -> Option<Vec<String>> {
    krate.modules[m].globs.iter().find_map(|glob| {
        let mut target = absolute(krate, m, glob, GLOB, hops + 1)?;
        let there = &krate.modules[krate.module_at(&target)?];
        let known = there.children.contains_key(name)
            || there.items.contains(name)
            || there.imports.iter().any(|imp| imp.name == name);
        known.then(|| {
            target.push(name.to_owned());
            target
        })
    })
}

/// The module whose file defines what the absolute path `abs` names.
fn defining_module(krate: &Crate, abs: &[String], hops: usize) -> Option<usize> {
    let mut m = 0;
    let mut i = 0;
    while let Some(&child) = abs.get(i).and_then(|s| krate.modules[m].children.get(s)) {
        m = child;
        i += 1;
    }
    let Some(name) = abs.get(i) else {
        return Some(m);
    };
    let module = &krate.modules[m];
    if module.items.contains(name) || hops >= MAX_HOPS {
        return Some(m);
    }
    if let Some(import) = module.imports.iter().find(|imp| &imp.name == name) {
        // An import of something outside the crate is no edge.
        let mut target = absolute(krate, m, &import.path, IMPORTED, hops + 1)?;
        target.extend(abs[i + 1..].iter().cloned());
        return defining_module(krate, &target, hops + 1);
    }
    if let Some(mut target) = through_glob(krate, m, name, hops) {
        target.extend(abs[i + 1..].iter().cloned());
        return defining_module(krate, &target, hops + 1);
    }
    Some(m)
}

/// The strongly connected components of more than one file, each with its edges.
pub fn circles(krate: &Crate, edges: &[Edge]) -> Vec<Circle> {
    let n = krate.files.len();
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
    for e in edges {
        next[e.from].push(e.to);
    }
    let component = strongly_connected(&next);
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (file, &c) in component.iter().enumerate() {
        groups.entry(c).or_default().push(file);
    }
    let mut out: Vec<Circle> = groups
        .into_values()
        .filter(|files| files.len() > 1)
        .map(|files| {
            let c = component[files[0]];
            let inside = edges
                .iter()
                .filter(|e| component[e.from] == c && component[e.to] == c)
                .cloned()
                .collect();
            Circle {
                files,
                edges: inside,
            }
        })
        .collect();
    out.sort_by_key(|c| c.files[0]);
    out
}

/// Tarjan's algorithm, iterative: the component of every node.
pub fn strongly_connected(next: &[Vec<usize>]) -> Vec<usize> {
    let n = next.len();
    const NONE: usize = usize::MAX;
    let (mut index, mut low, mut comp) = (vec![NONE; n], vec![0; n], vec![NONE; n]);
    let (mut on_stack, mut stack) = (vec![false; n], Vec::new());
    let (mut counter, mut components) = (0, 0);
    for start in 0..n {
        if index[start] != NONE {
            continue;
        }
        // (node, how many of its successors were visited)
        let mut work = vec![(start, 0usize)];
        while let Some(&mut (v, ref mut k)) = work.last_mut() {
            if *k == 0 {
                index[v] = counter;
                low[v] = counter;
                counter += 1;
                stack.push(v);
                on_stack[v] = true;
            }
            if let Some(&w) = next[v].get(*k) {
                *k += 1;
                if index[w] == NONE {
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(parent, _)) = work.last() {
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    comp[w] = components;
                    if w == v {
                        break;
                    }
                }
                components += 1;
            }
        }
    }
    comp
}

/// The shortest loop of files inside a circle, its first file repeated at the end.
pub fn shortest_loop(circle: &Circle) -> Vec<usize> {
    let mut best: Vec<usize> = Vec::new();
    for &start in &circle.files {
        // Breadth first from `start` until an edge leads back to it.
        let mut came_from: BTreeMap<usize, usize> = BTreeMap::new();
        let mut frontier = vec![start];
        'search: while !frontier.is_empty() {
            let mut next = Vec::new();
            for &v in &frontier {
                for e in circle.edges.iter().filter(|e| e.from == v) {
                    if e.to == start {
                        let mut path = vec![start, v];
                        let mut at = v;
                        while let Some(&p) = came_from.get(&at) {
                            path.push(p);
                            at = p;
                        }
                        path.pop();
                        path.reverse();
                        path.insert(0, start);
                        if best.is_empty() || path.len() < best.len() {
                            best = path;
                        }
                        break 'search;
                    }
                    if e.to != start && !came_from.contains_key(&e.to) {
                        came_from.insert(e.to, v);
                        next.push(e.to);
                    }
                }
            }
            frontier = next;
        }
    }
    best
}

/// A circle for a developer: its files, then each edge with the lines making it
/// (the first few lines of each, one path per line), marked when it goes to the
/// file's own parent or child.
pub fn describe(krate: &Crate, circle: &Circle, root: &Path) -> String {
    const SHOWN: usize = 4;
    let name = |f: usize| {
        let p = &krate.files[f];
        p.strip_prefix(root).unwrap_or(p).display().to_string()
    };
    let mut s = String::new();
    let files: Vec<String> = circle.files.iter().map(|&f| name(f)).collect();
    let _ = writeln!(
        s,
        "{}: a circle of {} files: {}",
        krate.label,
        files.len(),
        files.join(", ")
    );
    let shortest: Vec<String> = shortest_loop(circle).into_iter().map(name).collect();
    let _ = writeln!(s, "  shortest loop: {}", shortest.join(" -> "));
    let mut by_pair: BTreeMap<(usize, usize), Vec<&Edge>> = BTreeMap::new();
    for e in &circle.edges {
        by_pair.entry((e.from, e.to)).or_default().push(e);
    }
    for ((from, to), es) in by_pair {
        let (a, b) = (krate.file_module(from), krate.file_module(to));
        let relation = if krate.is_within(b, a) {
            " (to its own submodule)"
        } else if krate.is_within(a, b) {
            " (to its own parent)"
        } else {
            ""
        };
        let mut firsts: Vec<&Edge> = Vec::new();
        for e in es {
            if firsts.last().is_none_or(|last| last.line != e.line) {
                firsts.push(e);
            }
        }
        let mut lines: Vec<String> = firsts
            .iter()
            .take(SHOWN)
            .map(|e| format!("line {} `{}`", e.line, e.path))
            .collect();
        if firsts.len() > SHOWN {
            lines.push(format!("{} more lines", firsts.len() - SHOWN));
        }
        let (from, to) = (name(from), name(to));
        let _ = writeln!(s, "  {from} -> {to}{relation}: {}", lines.join(", "));
    }
    s
}
