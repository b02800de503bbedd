//! The workspace as the checks see it: its members (read from the root
//! `Cargo.toml` without a TOML library), each member's library and binary crate
//! roots and its `.rs` files.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// A workspace member: its package name and directory.
#[derive(Debug, Clone)]
pub struct Member {
    pub name: String,
    pub dir: PathBuf,
}

/// The workspace root: the parent of this crate's directory.
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

/// The quoted strings of the array assigned to `key` in section `[section]`.
fn string_array(manifest: &str, section: &str, key: &str) -> Vec<String> {
    let mut in_section = false;
    let mut collecting = false;
    let mut text = String::new();
    for line in manifest.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if !collecting && line.starts_with('[') {
            in_section = line == format!("[{section}]");
            continue;
        }
        if in_section && !collecting {
            if let Some((k, v)) = line.split_once('=') {
                if k.trim() == key {
                    collecting = true;
                    text.push_str(v);
                }
            }
        } else if collecting {
            text.push_str(line);
        }
        if collecting && text.contains(']') {
            break;
        }
    }
    text.split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect()
}

/// The `name` of a member's `[package]`.
fn package_name(manifest: &str) -> Option<String> {
    let mut in_package = false;
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_package = line == "[package]";
        } else if in_package {
            if let Some((k, v)) = line.split_once('=') {
                if k.trim() == "name" {
                    return v.split('"').nth(1).map(str::to_owned);
                }
            }
        }
    }
    None
}

/// The workspace's members, in the order of `members` (a `dir/*` entry expands to
/// every subdirectory holding a `Cargo.toml`, sorted).
pub fn members(root: &Path) -> io::Result<Vec<Member>> {
    let manifest = fs::read_to_string(root.join("Cargo.toml"))?;
    let mut dirs = Vec::new();
    for entry in string_array(&manifest, "workspace", "members") {
        if let Some(parent) = entry.strip_suffix("/*") {
            let mut found: Vec<PathBuf> = fs::read_dir(root.join(parent))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.join("Cargo.toml").is_file())
                .collect();
            found.sort();
            dirs.extend(found);
        } else {
            dirs.push(root.join(entry));
        }
    }
    let mut out = Vec::new();
    for dir in dirs {
        let text = fs::read_to_string(dir.join("Cargo.toml"))?;
        let name = package_name(&text).unwrap_or_else(|| dir.display().to_string());
        out.push(Member { name, dir });
    }
    Ok(out)
}

/// A member's library and binary crates: (label, root file) for `src/lib.rs`,
/// `src/main.rs`, `src/bin/*.rs` and `src/bin/*/main.rs` that exist. Test, bench and
/// example targets are test code and left out.
pub fn crate_roots(member: &Member) -> Vec<(String, PathBuf)> {
    let src = member.dir.join("src");
    let mut out = Vec::new();
    let lib = src.join("lib.rs");
    if lib.is_file() {
        out.push((format!("{} (lib)", member.name), lib));
    }
    let main = src.join("main.rs");
    if main.is_file() {
        out.push((format!("{} (bin)", member.name), main));
    }
    let mut bins: Vec<PathBuf> = fs::read_dir(src.join("bin"))
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            if p.extension().is_some_and(|e| e == "rs") {
                Some(p)
            } else {
                Some(p.join("main.rs")).filter(|m| m.is_file())
            }
        })
        .collect();
    bins.sort();
    for bin in bins {
        let shown = bin.strip_prefix(&member.dir).unwrap_or(&bin).display();
        out.push((format!("{} (bin {shown})", member.name), bin));
    }
    out
}

/// Directories that hold no code of ours: build output, and `vendor/` (copies of
/// dependencies, patched where upstream has a bug, kept as upstream wrote them).
const NOT_OURS: [&str; 2] = ["target", "vendor"];

/// Every `.rs` file under `root`, sorted, skipping [`NOT_OURS`] and hidden directories.
pub fn rust_files(root: &Path) -> io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for entry in fs::read_dir(&dir)? {
            let entry = entry?;
            let path = entry.path();
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let kind = entry.file_type()?;
            if kind.is_dir() {
                if !NOT_OURS.contains(&name.as_ref()) && !name.starts_with('.') {
                    dirs.push(path);
                }
            } else if kind.is_file() && name.ends_with(".rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_arrays_span_lines_and_skip_comments() {
        let manifest = "[package]\nmembers = [\"no\"]\n[workspace]\nresolver = \"2\"\n\
                        members = [\n  \"a\", # the first\n  \"b/*\",\n]\n\
                        default-members = [\"a\"]\n";
        assert_eq!(string_array(manifest, "workspace", "members"), ["a", "b/*"]);
        assert_eq!(package_name("[package]\nname = \"x\"\n"), Some("x".into()));
    }
}
