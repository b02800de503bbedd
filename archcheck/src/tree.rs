//! One crate's module tree, loaded from its root file the way rustc finds module
//! files: `mod x;` in `lib.rs`, `main.rs` or a `mod.rs` looks beside it (`x.rs` or
//! `x/mod.rs`), in any other `y.rs` under `y/`; inline `mod a { mod x; }` adds `a/`;
//! `#[path = "p"] mod x;` is relative to the declaring file's directory (inside an
//! inline module, to the directory its plain `mod` would use), and a file reached by
//! `#[path]` places its own children beside it, like a `mod.rs`.
//!
//! Test code is not part of the tree: `#[cfg(test)]` modules, any `mod tests`, and
//! files named `tests.rs` or `*_tests.rs`.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::parse::{parse_file, Import, ModBody};

/// One crate: its files, its modules and the paths written in them.
#[derive(Debug)]
pub struct Crate {
    /// A name for reports, such as `agent (lib)`.
    pub label: String,
    /// Every file of the crate, the root first.
    pub files: Vec<PathBuf>,
    /// Every module; module 0 is the crate root.
    pub modules: Vec<Module>,
    /// Every path that may name an item of the crate, with where it is written.
    pub refs: Vec<FileRef>,
    /// `mod x;` declarations whose file was not found (`file:line: mod x`).
    pub missing: Vec<String>,
}

/// One module of the tree.
#[derive(Debug, Default)]
pub struct Module {
    /// From the crate root: `["run", "plan"]` is `crate::run::plan`.
    pub path: Vec<String>,
    pub parent: Option<usize>,
    pub children: BTreeMap<String, usize>,
    /// The index in `Crate::files` of the file its items are written in.
    pub file: usize,
    /// Declared `mod x { … }` inside its parent's file.
    pub inline: bool,
    pub items: BTreeSet<String>,
    pub imports: Vec<Import>,
    pub local_imports: Vec<Import>,
    pub globs: Vec<Vec<String>>,
}

/// A path as written, with the module and file it is written in.
#[derive(Debug, Clone)]
pub struct FileRef {
    pub file: usize,
    pub module: usize,
    pub path: Vec<String>,
    pub line: usize,
}

/// Whether a file name marks test code (`tests.rs`, `*_tests.rs`).
pub fn is_test_file(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name == "tests.rs" || name.ends_with("_tests.rs")
}

impl Crate {
    /// Loads the crate whose root file (`src/lib.rs`, `src/main.rs`, …) is `root`.
    pub fn load(label: &str, root: &Path) -> io::Result<Crate> {
        let mut krate = Crate {
            label: label.to_owned(),
            files: Vec::new(),
            modules: vec![Module::default()],
            refs: Vec::new(),
            missing: Vec::new(),
        };
        let dir = root.parent().unwrap_or(Path::new("")).to_path_buf();
        // (file, its module, the directory its plain `mod x;` look in)
        let mut queue = vec![(root.to_path_buf(), 0usize, dir)];
        while let Some((file, module, child_dir)) = queue.pop() {
            let more = krate.load_file(&file, module, &child_dir)?;
            queue.extend(more.into_iter().rev());
        }
        Ok(krate)
    }

    /// Reads one file into module `module`; returns the child files to read.
    fn load_file(
        &mut self,
        file: &Path,
        module: usize,
        child_dir: &Path,
    ) -> io::Result<Vec<(PathBuf, usize, PathBuf)>> {
        let src = fs::read_to_string(file)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", file.display())))?;
        let file_index = self.files.len();
        self.files.push(file.to_path_buf());
        self.modules[module].file = file_index;
        let parsed = parse_file(&src);
        if parsed.test_only {
            return Ok(Vec::new());
        }
        let file_dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut scope_module = vec![module];
        let mut next = Vec::new();
        for (index, scope) in parsed.scopes.iter().enumerate() {
            if index > 0 {
                // An inline module: its declaration, in its parent scope, came first.
                let parent = scope_module[scope.parent.unwrap_or(0)];
                let name = scope.inline_path.last().cloned().unwrap_or_default();
                let id = self.add_child(parent, &name, file_index, true);
                scope_module.push(id);
            }
            let id = scope_module[index];
            let m = &mut self.modules[id];
            m.items.extend(scope.items.iter().cloned());
            m.imports.extend(scope.imports.iter().cloned());
            m.local_imports.extend(scope.local_imports.iter().cloned());
            m.globs.extend(scope.globs.iter().cloned());
            let mut inline_dir = child_dir.to_path_buf();
            inline_dir.extend(&scope.inline_path);
            for decl in &scope.mods {
                let ModBody::File(path_attr) = &decl.body else {
                    continue;
                };
                let (child, grandchild_dir) = match path_attr {
                    Some(p) => {
                        let base = if index == 0 { &file_dir } else { &inline_dir };
                        let child = base.join(p);
                        let dir = child.parent().unwrap_or(Path::new("")).to_path_buf();
                        (child, dir)
                    }
                    None => {
                        let flat = inline_dir.join(format!("{}.rs", decl.name));
                        let nested = inline_dir.join(&decl.name).join("mod.rs");
                        let child = if flat.exists() { flat } else { nested };
                        (child, inline_dir.join(&decl.name))
                    }
                };
                if is_test_file(&child) {
                    continue;
                }
                if !child.is_file() {
                    self.missing.push(format!(
                        "{}:{}: mod {}",
                        file.display(),
                        decl.line,
                        decl.name
                    ));
                    continue;
                }
                let id = self.add_child(id, &decl.name, file_index, false);
                next.push((child, id, grandchild_dir));
            }
        }
        for r in parsed.refs {
            self.refs.push(FileRef {
                file: file_index,
                module: scope_module[r.scope],
                path: r.path,
                line: r.line,
            });
        }
        Ok(next)
    }

    fn add_child(&mut self, parent: usize, name: &str, file: usize, inline: bool) -> usize {
        let id = self.modules.len();
        let mut path = self.modules[parent].path.clone();
        path.push(name.to_owned());
        self.modules.push(Module {
            path,
            parent: Some(parent),
            file,
            inline,
            ..Module::default()
        });
        self.modules[parent].children.insert(name.to_owned(), id);
        id
    }

    /// The module at an absolute path of module names, if every segment is one.
    pub fn module_at(&self, path: &[String]) -> Option<usize> {
        let mut m = 0;
        for seg in path {
            m = *self.modules[m].children.get(seg)?;
        }
        Some(m)
    }

    /// The module that file `f` holds (not one of its inline modules).
    pub fn file_module(&self, f: usize) -> usize {
        let own = self.modules.iter().position(|m| m.file == f && !m.inline);
        own.unwrap_or(0)
    }

    /// Whether module `m` is `ancestor` or inside it.
    pub fn is_within(&self, mut m: usize, ancestor: usize) -> bool {
        loop {
            if m == ancestor {
                return true;
            }
            match self.modules[m].parent {
                Some(p) => m = p,
                None => return false,
            }
        }
    }
}
