//! Architecture checks of the workspace, as a library its own tests run
//! (`cargo test -p archcheck`): the module import graph of every crate has no
//! circles, the agent links none of the design- or coordinator-side crates, the
//! sans-IO crates link neither tokio nor zenoh, and no `.rs` file is longer than
//! 500 lines. See ARCHITECTURE.md, "Checks".
//!
//! It reads the sources with a small tokenizer of its own instead of a Rust
//! front end (cargo-modules would build rust-analyzer in CI): module files are found
//! as rustc finds them, and names are followed through `use` and re-exports, but not
//! through macros or trait methods. That is enough to see which file needs which.

pub mod deps;
pub mod graph;
pub mod lex;
pub mod parse;
pub mod tree;
pub mod workspace;
