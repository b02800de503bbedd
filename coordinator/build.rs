//! Links the `coordinator` binary as a position-dependent executable (`-no-pie`) on
//! Linux. Every agent process is an exec of it (`coordinator agent`), a thousand at
//! once: as a PIE each had to apply ~38,000 relative relocations at start-up and copy
//! the 600 KB of pages they write (`.data.rel.ro`), a third of an agent's private
//! memory and ~8 % of a 1000-agent start-up (BENCHMARKS.md, "Start-up"). Without
//! PIE the linker resolves them once and those pages stay shared with the file. The
//! cost: the executable's own image is not placed at a random address (its heap,
//! stack, libraries and mappings still are). `agent/build.rs` does the same.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}
