//! The swarm model, pure: the dissertation's models (R. P. Samples, 2009), their parameters and
//! presets, the tracking controller, the switched social potential, metrics, the trajectory
//! digest and the in-process reference simulator.
//!
//! Two layers, imported one way: [`model`] is one robot's step and everything it needs, and
//! imports nothing above it; [`run`] is a whole run (configuration, presets, metrics, digest,
//! record, summary and the simulator), built on the model. [`usage`] is the one error line both
//! layers and every binary share.
//!
//! It is *not* the transport: no I/O, no clock, no global state. Time comes in as step counts and
//! random streams are seeded explicitly, so one seed gives one trajectory in any process.
//!
//! ```
//! use swarm_common::run::{config::RngMode, preset, sim::Simulation};
//! let mut cfg = preset::by_name("flock-2d").unwrap();
//! cfg.rng = RngMode::Dissertation;
//! let mut sim = Simulation::new(&cfg).unwrap();
//! sim.run_with(|_| {});
//! assert_eq!(sim.digest().hex(), "cacb57527c266656"); // the original MATLAB code, seed 1
//! ```

pub mod model;
pub mod run;
pub mod usage;
