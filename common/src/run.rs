//! A whole run, built on [`crate::model`]: its configuration and presets, the metrics and the
//! flocking track, the digest, the record, the summary every backend prints, and the in-process
//! reference simulator.

pub mod config;
pub mod digest;
pub mod event;
pub mod extremes;
pub mod file;
pub mod flocking;
pub mod metrics;
pub mod observer;
pub mod palette;
pub mod preset;
pub mod record;
pub mod resume;
pub mod sim;
pub mod spectral;
pub mod summary;
