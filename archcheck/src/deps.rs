//! What a package links, from `cargo tree`: which packages matching a list of names
//! (`tokio`, or a family such as `zenoh-*`) are in its normal dependency tree, and for each one whether it
//! comes in through our own crates or only through a third-party crate we accept
//! as it is (zenoh's own crates read their configuration with `toml`: the agent
//! can link zenoh without choosing `toml`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// A package of a listing: its name and the `name@version` that selects it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Package {
    pub name: String,
    pub spec: String,
}

/// A forbidden package found in a tree.
#[derive(Debug, Clone)]
pub struct Finding {
    pub spec: String,
    /// `cargo tree -i <spec>`: every way the package gets in.
    pub paths: String,
    /// It gets in only through the accepted third-party crates.
    pub carried: bool,
}

/// Runs `cargo tree` in the workspace with `args` and returns its output; cargo is
/// the one running the tests (`CARGO`), else the one that built this crate, else
/// `cargo` from `PATH`.
pub fn cargo_tree(root: &Path, args: &[&str]) -> Result<String, String> {
    let built_by = option_env!("CARGO").unwrap_or("cargo");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| built_by.to_owned());
    let out = Command::new(&cargo)
        .arg("tree")
        .args(args)
        .current_dir(root)
        .output()
        .map_err(|e| format!("running {cargo} tree: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "`{cargo} tree {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Whether package `name` matches `pattern`: the same name, or for `family-*` any
/// name starting with `family-`.
pub fn matches(name: &str, pattern: &str) -> bool {
    match pattern.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => name == pattern,
    }
}

/// One line of a listing without its prefix: the package and its depth, if the
/// listing was made with `--prefix depth`.
fn package_line(line: &str) -> Option<(usize, Package)> {
    let digits = line.chars().take_while(char::is_ascii_digit).count();
    let depth = line[..digits].parse().unwrap_or(0);
    let mut words = line[digits..].split_whitespace();
    let name = words.next()?.to_owned();
    let version = words.next()?.trim_start_matches('v');
    let spec = format!("{name}@{version}");
    Some((depth, Package { name, spec }))
}

/// The packages of a `cargo tree --prefix none` listing, sorted and deduplicated.
pub fn packages(listing: &str) -> Vec<Package> {
    let mut out: Vec<Package> = listing
        .lines()
        .filter_map(|l| package_line(l).map(|(_, p)| p))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// In an inverted listing (`cargo tree -i <spec> -p <top> --prefix depth`), whether
/// `top` reaches the inverted package through a path that avoids every crate of
/// packages matching `carriers`.
pub fn reached_avoiding(inverted: &str, top: &str, carriers: &[&str]) -> bool {
    // Each line depends on the nearest line above it one level less deep; a
    // repeated package (`(*)`) has its dependents printed where it first appears,
    // so edges are kept per package, not per line.
    let mut dependents: BTreeMap<String, Vec<Package>> = BTreeMap::new();
    let mut above: Vec<Package> = Vec::new();
    let mut root = None;
    for (depth, package) in inverted.lines().filter_map(package_line) {
        above.truncate(depth);
        match above.last() {
            Some(parent) => dependents
                .entry(parent.spec.clone())
                .or_default()
                .push(package.clone()),
            None => root = root.or(Some(package.clone())),
        }
        above.push(package);
    }
    let Some(root) = root else { return false };
    let mut seen = BTreeSet::new();
    let mut todo = vec![root];
    while let Some(p) = todo.pop() {
        if p.name == top {
            return true;
        }
        if carriers.iter().any(|c| matches(&p.name, c)) || !seen.insert(p.spec.clone()) {
            continue;
        }
        todo.extend(dependents.get(&p.spec).into_iter().flatten().cloned());
    }
    false
}

/// The packages matching `forbidden` in `top`'s normal dependency tree, each
/// with the paths that bring it in.
pub fn forbidden_in(
    root: &Path,
    top: &str,
    forbidden: &[&str],
    carriers: &[&str],
) -> Result<Vec<Finding>, String> {
    let listing = cargo_tree(root, &["-p", top, "-e", "normal", "--prefix", "none"])?;
    let mut out = Vec::new();
    for package in packages(&listing) {
        if !forbidden.iter().any(|f| matches(&package.name, f)) {
            continue;
        }
        let spec = package.spec.as_str();
        let inverted = cargo_tree(root, &["-i", spec, "-p", top, "-e", "normal"])?;
        let depths = ["-i", spec, "-p", top, "-e", "normal", "--prefix", "depth"];
        let carried = !reached_avoiding(&cargo_tree(root, &depths)?, top, carriers);
        out.push(Finding {
            spec: package.spec,
            paths: inverted,
            carried,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listings_give_packages() {
        let listing = "agent v0.1.0 (/w/agent)\ntoml v0.8.2\nserde v1.0.0 (*)\nserde v1.0.0\n";
        let names: Vec<String> = packages(listing).into_iter().map(|p| p.spec).collect();
        assert_eq!(names, ["agent@0.1.0", "serde@1.0.0", "toml@0.8.2"]);
        assert!(matches("zenoh-config", "zenoh-*") && matches("zenoh", "zenoh"));
        assert!(!matches("zenohish", "zenoh-*") && !matches("zenoh-config", "zenoh"));
    }

    #[test]
    fn a_package_carried_only_by_zenoh_is_not_reached() {
        let only_zenoh = "0toml v0.9.12\n1zenoh-config v1.10.2\n2zenoh v1.10.2\n3agent v0.1.0\n\
                          3net v0.1.0\n4agent v0.1.0\n2zenoh-link v1.10.2\n3zenoh v1.10.2 (*)\n";
        assert!(!reached_avoiding(
            only_zenoh,
            "agent",
            &["zenoh", "zenoh-*"]
        ));
        let ours = "0toml v0.8.23\n1common v0.1.0\n2agent v0.1.0\n";
        assert!(reached_avoiding(ours, "agent", &["zenoh", "zenoh-*"]));
        // b depends on a, which is also under zenoh: a's dependents are printed once.
        let repeated = "0csv v1\n1a v1\n2zenoh v1\n3agent v0.1.0\n2b v1\n3agent v0.1.0\n\
                        1c v1\n2a v1 (*)\n";
        assert!(reached_avoiding(repeated, "agent", &["zenoh", "zenoh-*"]));
        let hidden = "0csv v1\n1x v1\n2zenoh v1\n3agent v0.1.0\n1y v1\n2x v1 (*)\n";
        assert!(!reached_avoiding(hidden, "agent", &["zenoh", "zenoh-*"]));
    }
}
