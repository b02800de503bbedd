//! Links the standalone `agent` binary as a position-dependent executable
//! (`-no-pie`) on Linux, for the reason `coordinator/build.rs` gives: no dynamic
//! relocations to apply at each agent's start, and their pages shared.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}
