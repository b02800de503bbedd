//! What one source file declares and refers to, read from its tokens: its module
//! declarations (`mod x;`, `#[path] mod x;`, inline `mod x { … }`), the names its
//! modules define and import, and every path that may name an item of the crate
//! (`use` trees and path expressions such as `crate::a::f()` or `super::B`).
//!
//! Test-only code is left out: an item under `#[cfg(test)]` (or `cfg(all(test, …))`),
//! any `mod tests`, and a file that starts with `#![cfg(test)]`.

use std::collections::BTreeSet;

use crate::lex::{tokenize, Kind, Token};

/// One file, read.
#[derive(Debug, Default)]
pub struct FileParse {
    /// The file starts with `#![cfg(test)]`: nothing in it counts.
    pub test_only: bool,
    /// Scope 0 is the file's own module; the others are its inline modules, each
    /// after its parent.
    pub scopes: Vec<Scope>,
    /// Every path that may refer to an item of the crate, in file order.
    pub refs: Vec<Ref>,
}

/// A module's part of a file: the file's own module or an inline `mod x { … }`.
#[derive(Debug, Default)]
pub struct Scope {
    /// The inline modules from the file's module down to this one (empty for scope 0).
    pub inline_path: Vec<String>,
    /// The enclosing scope (none for scope 0).
    pub parent: Option<usize>,
    /// The child modules declared here.
    pub mods: Vec<ModDecl>,
    /// The names of the items defined here (fn, struct, enum, trait, type, const,
    /// static, macro_rules).
    pub items: BTreeSet<String>,
    /// The names brought in by `use` at item level: other modules can reach them
    /// through this one (`crate::x::Name` where `x` has `use y::Name`).
    pub imports: Vec<Import>,
    /// Names brought in by `use` inside function bodies: only this scope's own paths
    /// see them.
    pub local_imports: Vec<Import>,
    /// Glob imports (`use x::*`) at item level.
    pub globs: Vec<Vec<String>>,
}

/// A child module declared in a scope.
#[derive(Debug)]
pub struct ModDecl {
    pub name: String,
    pub line: usize,
    pub body: ModBody,
}

/// Where a child module's contents are.
#[derive(Debug, PartialEq, Eq)]
pub enum ModBody {
    /// `mod x;` in its own file, at the `#[path]` given if any.
    File(Option<String>),
    /// `mod x { … }`: the scope of that index.
    Inline(usize),
}

/// A name a `use` brings into scope and the path it stands for.
#[derive(Debug, Clone)]
pub struct Import {
    pub name: String,
    pub path: Vec<String>,
}

/// A path that may name an item of the crate: the segments as written (`crate`,
/// `self` and `super` included), the scope it is written in and its line.
#[derive(Debug, Clone)]
pub struct Ref {
    pub scope: usize,
    pub path: Vec<String>,
    pub line: usize,
}

/// A `use` tree's leaf.
struct Leaf {
    path: Vec<String>,
    name: Option<String>,
    glob: bool,
    line: usize,
}

/// Reads a file's source.
pub fn parse_file(src: &str) -> FileParse {
    let toks = tokenize(src);
    let mut p = Parser {
        toks: &toks,
        out: FileParse {
            scopes: vec![Scope::default()],
            ..FileParse::default()
        },
    };
    p.run();
    p.out
}

struct Parser<'a> {
    toks: &'a [Token],
    out: FileParse,
}

/// Keywords that start (or qualify) an item, after which a pending `#[cfg(test)]`
/// leaves the whole item out.
const ITEM_WORDS: &[&str] = &[
    "fn",
    "struct",
    "enum",
    "trait",
    "type",
    "const",
    "static",
    "impl",
    "extern",
    "macro_rules",
    "unsafe",
    "async",
];

impl Parser<'_> {
    fn tok(&self, i: usize) -> Option<&Token> {
        self.toks.get(i)
    }

    fn ident(&self, i: usize) -> Option<&str> {
        self.tok(i).and_then(Token::ident)
    }

    fn is(&self, i: usize, c: char) -> bool {
        self.tok(i).is_some_and(|t| t.is(c))
    }

    fn is_sep(&self, i: usize) -> bool {
        self.tok(i).is_some_and(|t| t.kind == Kind::PathSep)
    }

    fn run(&mut self) {
        // (scope, brace depth of its body)
        let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
        let mut depth = 0usize;
        let mut test_attr = false;
        let mut path_attr: Option<String> = None;
        let mut i = 0;
        while i < self.toks.len() {
            let (scope, scope_depth) = *stack.last().expect("the file scope stays");
            let item_level = depth == scope_depth;
            let t = &self.toks[i];
            if t.is('#') {
                let inner = self.is(i + 1, '!');
                let open = if inner { i + 2 } else { i + 1 };
                if self.is(open, '[') {
                    let close = self.matching(open);
                    let (is_test, path) = self.attribute(open + 1, close);
                    if inner && is_test && stack.len() == 1 && depth == 0 {
                        self.out.test_only = true;
                        return;
                    }
                    if !inner {
                        test_attr |= is_test;
                        path_attr = path.or(path_attr);
                    }
                    i = close + 1;
                    continue;
                }
            }
            if t.is_word("pub") {
                i += 1;
                if self.is(i, '(') {
                    i = self.matching(i) + 1;
                }
                continue;
            }
            let word = t.ident().unwrap_or("");
            if word == "mod" && self.ident(i + 1).is_some() {
                let name = self.ident(i + 1).unwrap_or_default().to_owned();
                let line = t.line;
                if test_attr || name == "tests" {
                    i = self.skip_item(i);
                } else if self.is(i + 2, '{') {
                    let index = self.out.scopes.len();
                    let mut inline_path = self.out.scopes[scope].inline_path.clone();
                    inline_path.push(name.clone());
                    self.out.scopes.push(Scope {
                        inline_path,
                        parent: Some(scope),
                        ..Scope::default()
                    });
                    let body = ModBody::Inline(index);
                    self.out.scopes[scope]
                        .mods
                        .push(ModDecl { name, line, body });
                    depth += 1;
                    stack.push((index, depth));
                    i += 3;
                } else {
                    let body = ModBody::File(path_attr.take());
                    self.out.scopes[scope]
                        .mods
                        .push(ModDecl { name, line, body });
                    i += 2;
                }
                test_attr = false;
                path_attr = None;
                continue;
            }
            if word == "use" {
                if test_attr {
                    i = self.skip_item(i);
                } else {
                    i = self.use_item(i, scope, item_level);
                }
                test_attr = false;
                path_attr = None;
                continue;
            }
            if ITEM_WORDS.contains(&word) {
                if test_attr {
                    i = self.skip_item(i);
                    test_attr = false;
                    path_attr = None;
                    continue;
                }
                if item_level {
                    if let Some(name) = self.item_name(i) {
                        self.out.scopes[scope].items.insert(name);
                    }
                }
            }
            test_attr = false;
            path_attr = None;
            if t.is('{') {
                depth += 1;
            } else if t.is('}') {
                depth = depth.saturating_sub(1);
                if stack.len() > 1 && depth < scope_depth {
                    stack.pop();
                }
            } else if let Some(first) = t.ident() {
                let starts = i == 0 || !(self.is_sep(i - 1) || self.is(i - 1, '.'));
                if starts && self.is_sep(i + 1) && self.ident(i + 2).is_some() {
                    let mut path = vec![first.to_owned()];
                    let mut j = i + 1;
                    while self.is_sep(j) {
                        match self.ident(j + 1) {
                            Some(seg) => path.push(seg.to_owned()),
                            None => break,
                        }
                        j += 2;
                    }
                    let line = t.line;
                    self.out.refs.push(Ref { scope, path, line });
                    i = j;
                    continue;
                }
            }
            i += 1;
        }
    }

    /// The index of the bracket closing the one at `open`, or the last token.
    fn matching(&self, open: usize) -> usize {
        let mut depth = 0usize;
        for (k, t) in self.toks.iter().enumerate().skip(open) {
            if t.is('(') || t.is('[') || t.is('{') {
                depth += 1;
            } else if t.is(')') || t.is(']') || t.is('}') {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return k;
                }
            }
        }
        self.toks.len().saturating_sub(1)
    }

    /// Whether the attribute in `toks[from..to]` is `cfg(test)` (or a `cfg` that
    /// needs `test` without `not` or `any`), and its `path = "…"` if it is one.
    fn attribute(&self, from: usize, to: usize) -> (bool, Option<String>) {
        let body = &self.toks[from..to.max(from)];
        let words: Vec<&str> = body.iter().filter_map(Token::ident).collect();
        let is_test = words.first() == Some(&"cfg")
            && words.contains(&"test")
            && !words.contains(&"not")
            && !words.contains(&"any");
        let path = match body {
            [p, eq, Token {
                kind: Kind::Str(s), ..
            }] if p.is_word("path") && eq.is('=') => Some(s.clone()),
            _ => None,
        };
        (is_test, path)
    }

    /// The index after the item starting at `i`: after its `;`, or after the brace
    /// closing its body.
    fn skip_item(&self, mut i: usize) -> usize {
        let mut depth = 0usize;
        while let Some(t) = self.tok(i) {
            if t.is('(') || t.is('[') {
                depth += 1;
            } else if t.is(')') || t.is(']') {
                depth = depth.saturating_sub(1);
            } else if t.is(';') && depth == 0 {
                return i + 1;
            } else if t.is('{') && depth == 0 {
                return self.matching(i) + 1;
            }
            i += 1;
        }
        i
    }

    /// The name an item keyword at `i` defines, if it names one itself (`const fn`
    /// leaves it to the `fn` that follows).
    fn item_name(&self, i: usize) -> Option<String> {
        let word = self.ident(i)?;
        let next = self.ident(i + 1);
        let name = match word {
            "fn" | "struct" | "enum" | "trait" | "type" => next,
            "const" => next.filter(|n| !["fn", "unsafe", "async", "extern"].contains(n)),
            "static" if next == Some("mut") => self.ident(i + 2),
            "static" => next,
            "macro_rules" if self.is(i + 1, '!') => self.ident(i + 2),
            _ => None,
        }?;
        Some(name.to_owned())
    }

    /// Reads the `use` item at `i` into references and imports; returns the index
    /// after its `;`.
    fn use_item(&mut self, i: usize, scope: usize, item_level: bool) -> usize {
        let mut j = i + 1;
        let mut leaves = Vec::new();
        if !self.is_sep(j) {
            self.use_tree(&mut j, Vec::new(), &mut leaves);
        }
        while self.tok(j).is_some_and(|t| !t.is(';')) {
            j += 1;
        }
        for leaf in leaves {
            let path = leaf.path;
            if path.is_empty() {
                continue;
            }
            let line = leaf.line;
            self.out.refs.push(Ref {
                scope,
                path: path.clone(),
                line,
            });
            let s = &mut self.out.scopes[scope];
            match (leaf.glob, leaf.name) {
                (true, _) if item_level => s.globs.push(path),
                (false, Some(name)) if item_level => s.imports.push(Import { name, path }),
                (false, Some(name)) => s.local_imports.push(Import { name, path }),
                _ => {}
            }
        }
        j + 1
    }

    fn use_tree(&self, j: &mut usize, mut segs: Vec<String>, out: &mut Vec<Leaf>) {
        loop {
            let Some(t) = self.tok(*j) else { return };
            let line = t.line;
            if t.is('{') {
                *j += 1;
                while self.tok(*j).is_some_and(|t| !t.is('}')) {
                    let before = *j;
                    self.use_tree(j, segs.clone(), out);
                    if self.is(*j, ',') {
                        *j += 1;
                    } else if *j == before {
                        *j += 1; // not a use tree: step over it
                    }
                }
                *j += 1;
                return;
            }
            if t.is('*') {
                *j += 1;
                out.push(Leaf {
                    path: segs,
                    name: None,
                    glob: true,
                    line,
                });
                return;
            }
            let Some(seg) = t.ident() else { return };
            segs.push(seg.to_owned());
            *j += 1;
            if self.is_sep(*j) {
                *j += 1;
                continue;
            }
            let mut name = Some(seg.to_owned());
            if self.ident(*j) == Some("as") {
                name = self.ident(*j + 1).filter(|n| *n != "_").map(str::to_owned);
                *j += 2;
            }
            if segs.last().map(String::as_str) == Some("self") {
                segs.pop();
                if name.as_deref() == Some("self") {
                    name = segs.last().cloned();
                }
            }
            out.push(Leaf {
                path: segs,
                name,
                glob: false,
                line,
            });
            return;
        }
    }
}
