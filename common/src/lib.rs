//! The swarm model, pure: the dissertation's models (R. P. Samples, 2009), their parameters and
//! presets, the tracking controller, the switched social potential, metrics, the trajectory
//! digest and the in-process reference simulator.
//!
//! It is *not* the transport: no I/O, no clock, no global state. Time comes in as step counts and
//! random streams are seeded explicitly, so one seed gives one trajectory in any process.
//!
//! ```
//! use swarm_common::{config::RngMode, preset, sim::Simulation};
//! let mut cfg = preset::by_name("flock-2d").unwrap();
//! cfg.rng = RngMode::Dissertation;
//! let mut sim = Simulation::new(&cfg).unwrap();
//! sim.run_with(|_| {});
//! assert_eq!(sim.digest().hex(), "cacb57527c266656"); // the original MATLAB code, seed 1
//! ```

pub mod apf;
pub mod config;
pub mod controller;
pub mod digest;
pub mod drive;
pub mod event;
pub mod extremes;
pub mod flocking;
pub mod geometry;
pub mod grid;
pub mod id;
pub mod kinematics;
pub mod law;
pub mod metrics;
pub mod neighbours;
pub mod pair;
pub mod palette;
pub mod params;
pub mod potential;
pub mod preset;
pub mod record;
pub mod resume;
pub mod rng;
pub mod schedule;
pub mod sensing;
pub mod sim;
pub mod spectral;
pub mod state;
pub mod step;
pub mod summary;
pub mod usage;
