//! The workspace's cross-process tests, one module a subject, linked as one binary: each test
//! binary links the whole transport, the bridge and the viewer, so ten of them took ten links
//! a build. The fuzzer stays a binary of its own: it counts allocations with a global
//! allocator, which would count every other test's too.

mod beyond;
mod bridge;
mod faults;
mod foxglove;
mod layering;
mod monitor;
mod neighbours;
mod processes;
mod scale;
mod trust;
