//! No code: this crate exists for its dependency list (see its `Cargo.toml`), which gives every
//! package set of the workspace one resolved feature set.
