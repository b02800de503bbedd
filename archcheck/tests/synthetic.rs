//! The import graph on small source trees written to a temporary directory: that
//! circles are found and trees without one pass, and that `super`, `#[path]`,
//! inline modules, `use` groups, re-exports and test code are read as rustc reads
//! them.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use archcheck::graph;
use archcheck::tree::Crate;

/// A source tree in a fresh temporary directory, removed when dropped.
struct Tree(PathBuf);

impl Tree {
    fn new(files: &[(&str, &str)]) -> Tree {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("archcheck-{}-{n}", std::process::id()));
        for (path, text) in files {
            let file = dir.join(path);
            fs::create_dir_all(file.parent().expect("a file has a directory")).unwrap();
            fs::write(file, text).unwrap();
        }
        Tree(dir)
    }

    fn load(&self) -> Crate {
        Crate::load("test", &self.0.join("src/lib.rs")).expect("loading the tree")
    }

    fn name(&self, krate: &Crate, f: usize) -> String {
        let p: &Path = &krate.files[f];
        p.strip_prefix(self.0.join("src"))
            .unwrap()
            .display()
            .to_string()
    }

    /// Every edge as `from -> to`, sorted and deduplicated.
    fn edges(&self) -> Vec<String> {
        let k = self.load();
        let mut out: Vec<String> = graph::edges(&k)
            .iter()
            .map(|e| format!("{} -> {}", self.name(&k, e.from), self.name(&k, e.to)))
            .collect();
        out.sort();
        out.dedup();
        out
    }

    /// Every circle as its sorted files.
    fn circles(&self) -> Vec<Vec<String>> {
        let k = self.load();
        let edges = graph::edges(&k);
        graph::circles(&k, &edges)
            .iter()
            .map(|c| {
                let mut files: Vec<String> = c.files.iter().map(|&f| self.name(&k, f)).collect();
                files.sort();
                files
            })
            .collect()
    }
}

impl Drop for Tree {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

#[test]
fn a_circle_is_found_with_its_lines() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod a;\nmod b;\nmod c;\n"),
        ("src/a.rs", "use crate::b::B;\npub struct A;\n"),
        (
            "src/b.rs",
            "pub struct B;\nfn f() {\n    let _ = crate::c::C;\n}\n",
        ),
        (
            "src/c.rs",
            "pub struct C;\nfn g() -> crate::a::A {\n    crate::a::A\n}\n",
        ),
    ]);
    assert_eq!(t.circles(), [["a.rs", "b.rs", "c.rs"]]);
    let k = t.load();
    let edges = graph::edges(&k);
    let circle = &graph::circles(&k, &edges)[0];
    let text = graph::describe(&k, circle, &t.0);
    assert!(
        text.contains("src/a.rs -> src/b.rs: line 1 `crate::b::B`"),
        "{text}"
    );
    assert!(
        text.contains("src/b.rs -> src/c.rs: line 3 `crate::c::C`"),
        "{text}"
    );
    assert!(
        text.contains("line 2 `crate::a::A`, line 3 `crate::a::A`"),
        "{text}"
    );
    let shortest: Vec<String> = graph::shortest_loop(circle)
        .into_iter()
        .map(|f| t.name(&k, f))
        .collect();
    assert_eq!(shortest, ["a.rs", "b.rs", "c.rs", "a.rs"]);
}

#[test]
fn a_tree_without_a_circle_passes() {
    let t = Tree::new(&[
        ("src/lib.rs", "pub mod a;\npub mod b;\npub use a::A;\n"),
        ("src/a.rs", "use crate::b::B;\npub struct A(B);\n"),
        (
            "src/b.rs",
            "pub struct B;\n// crate::a::A in a comment\nconst S: &str = \"crate::a::A\";\n",
        ),
    ]);
    assert!(t.circles().is_empty());
    assert_eq!(t.edges(), ["a.rs -> b.rs", "lib.rs -> a.rs"]);
}

#[test]
fn super_and_self_resolve_from_the_files_module() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod m;\nmod top;\n"),
        ("src/top.rs", "pub struct T;\n"),
        ("src/m/mod.rs", "mod x;\nmod y;\n"),
        ("src/m/x.rs", "use super::y::Y;\nuse super::super::top::T;\npub fn g() {}\n"),
        ("src/m/y.rs", "pub struct Y;\nfn f() {\n    use self::inner::I;\n    use crate::top::T as Renamed;\n    super::x::g();\n}\nmod inner {\n    pub struct I;\n    fn h() { super::super::x::g() }\n}\n"),
    ]);
    // The `use` inside `f` counts like one at the top.
    assert_eq!(
        t.edges(),
        [
            "m/x.rs -> m/y.rs",
            "m/x.rs -> top.rs",
            "m/y.rs -> m/x.rs",
            "m/y.rs -> top.rs"
        ]
    );
    assert_eq!(t.circles(), [["m/x.rs", "m/y.rs"]]);
}

#[test]
fn a_child_and_its_parent_naming_each_other_are_a_circle() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod m;\n"),
        (
            "src/m/mod.rs",
            "mod child;\npub struct Shared;\npub fn run() {\n    child::go();\n}\n",
        ),
        ("src/m/child.rs", "use super::Shared;\npub fn go() {}\n"),
    ]);
    assert_eq!(t.circles(), [["m/child.rs", "m/mod.rs"]]);
    let k = t.load();
    let edges = graph::edges(&k);
    let text = graph::describe(&k, &graph::circles(&k, &edges)[0], &t.0);
    assert!(
        text.contains("src/m/child.rs -> src/m/mod.rs (to its own parent)"),
        "{text}"
    );
    assert!(
        text.contains("src/m/mod.rs -> src/m/child.rs (to its own submodule)"),
        "{text}"
    );
}

#[test]
fn a_reexport_is_followed_to_where_the_item_is_defined() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod facade;\nmod user;\n"),
        (
            "src/facade/mod.rs",
            "mod inner;\npub use inner::Thing;\npub use self::inner::*;\n",
        ),
        (
            "src/facade/inner.rs",
            "pub struct Thing;\npub fn other() {}\n",
        ),
        (
            "src/user.rs",
            "use crate::facade::Thing;\nfn f() { crate::facade::other() }\n",
        ),
    ]);
    assert_eq!(
        t.edges(),
        [
            "facade/mod.rs -> facade/inner.rs",
            "user.rs -> facade/inner.rs"
        ]
    );
    // The parent re-exports the child, the child needs nothing of it: no circle.
    assert!(t.circles().is_empty());
}

#[test]
fn path_attributes_and_non_mod_rs_files_find_their_children() {
    let t = Tree::new(&[
        (
            "src/lib.rs",
            "#[path = \"elsewhere/impl_a.rs\"]\nmod a;\nmod b;\n",
        ),
        (
            "src/elsewhere/impl_a.rs",
            "mod inner;\npub fn f() { crate::b::g() }\n",
        ),
        ("src/elsewhere/inner.rs", "pub struct I;\n"),
        ("src/b.rs", "mod c;\npub fn g() {}\n"),
        (
            "src/b/c.rs",
            "fn h() { crate::a::f(); super::super::a::inner::I; }\n",
        ),
    ]);
    let k = t.load();
    assert!(k.missing.is_empty(), "{:?}", k.missing);
    let mut files: Vec<String> = (0..k.files.len()).map(|f| t.name(&k, f)).collect();
    files.sort();
    assert_eq!(
        files,
        [
            "b.rs",
            "b/c.rs",
            "elsewhere/impl_a.rs",
            "elsewhere/inner.rs",
            "lib.rs"
        ]
    );
    assert_eq!(
        t.edges(),
        [
            "b/c.rs -> elsewhere/impl_a.rs",
            "b/c.rs -> elsewhere/inner.rs",
            "elsewhere/impl_a.rs -> b.rs"
        ]
    );
    assert!(t.circles().is_empty());
}

#[test]
fn inline_modules_belong_to_their_file() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod a;\nmod outer {\n    pub mod inner {\n        pub struct I;\n        mod deep;\n    }\n    pub fn g() { crate::a::f(); }\n}\n"),
        ("src/outer/inner/deep.rs", "pub struct D;\n"),
        ("src/a.rs", "pub fn f() {}\nfn h() { let _ = crate::outer::inner::I; }\n"),
    ]);
    let k = t.load();
    assert!(k.missing.is_empty(), "{:?}", k.missing);
    assert_eq!(t.circles(), [["a.rs", "lib.rs"]]);
}

#[test]
fn test_code_is_left_out() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod a;\nmod b;\n"),
        ("src/a.rs", "pub fn f() {}\n#[cfg(test)]\nmod tests;\n#[cfg(test)]\nuse crate::b::B;\n#[cfg(all(test, unix))]\nfn helper() { crate::b::g() }\nmod tests {\n    use crate::b::B;\n}\n#[path = \"a_tests.rs\"]\nmod more;\n"),
        ("src/a/tests.rs", "use crate::b::B;\n"),
        ("src/a_tests.rs", "use crate::b::B;\n"),
        ("src/b.rs", "use crate::a::f;\npub struct B;\npub fn g() {}\n#[cfg(not(test))]\nfn real() {}\n"),
    ]);
    assert!(t.circles().is_empty());
    assert_eq!(t.edges(), ["b.rs -> a.rs"]);
    let k = t.load();
    assert_eq!(k.files.len(), 3, "tests.rs and a_tests.rs are not read");
    let b = k.modules.iter().find(|m| m.path == ["b"]).unwrap();
    assert!(b.items.contains("real"), "cfg(not(test)) is normal code");
}

#[test]
fn use_groups_renames_and_module_imports() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod a;\nmod b;\nmod user;\n"),
        ("src/a.rs", "pub struct X;\n"),
        ("src/b/mod.rs", "pub mod c;\npub mod d;\npub struct Bee;\n"),
        ("src/b/c.rs", "pub struct C;\n"),
        ("src/b/d.rs", "pub fn go() {}\n"),
        ("src/user.rs", "use crate::{a::X, b::{self, c, d as dd}};\nfn f() {\n    dd::go();\n    let _ = c::C;\n    let _ = b::Bee;\n}\n"),
    ]);
    assert_eq!(
        t.edges(),
        [
            "user.rs -> a.rs",
            "user.rs -> b/c.rs",
            "user.rs -> b/d.rs",
            "user.rs -> b/mod.rs"
        ]
    );
    let k = t.load();
    let lines: Vec<(usize, String)> = graph::edges(&k)
        .iter()
        .map(|e| (e.line, e.path.clone()))
        .collect();
    assert!(lines.contains(&(3, "dd::go".to_owned())), "{lines:?}");
    assert!(lines.contains(&(1, "crate::b::d".to_owned())), "{lines:?}");
}

#[test]
fn names_from_a_glob_import_resolve() {
    let t = Tree::new(&[
        ("src/lib.rs", "mod m;\n"),
        ("src/m/mod.rs", "mod a;\nmod b;\npub use b::Bee;\n"),
        ("src/m/a.rs", "use super::*;\nuse Kind::*;\nenum Kind { One }\nfn f() {\n    b::g();\n    let _ = Bee;\n    let _ = One;\n}\n"),
        ("src/m/b.rs", "pub struct Bee;\npub fn g() {}\n"),
    ]);
    // `use super::*` needs the parent; `b::g` is found through it.
    assert_eq!(
        t.edges(),
        [
            "m/a.rs -> m/b.rs",
            "m/a.rs -> m/mod.rs",
            "m/mod.rs -> m/b.rs"
        ]
    );
}
