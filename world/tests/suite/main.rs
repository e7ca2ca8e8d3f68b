//! `swarm-world` as a user runs it, one module a subject, linked as one binary: the command
//! line and its contract (`cli`), `diff`, memory, output, resume and scale.

mod cli;
mod diff;
mod memory;
mod output;
mod resume;
mod scale;
mod support;
