//! One robot's step and everything it needs: the potential, the tracking controller, the laws,
//! sensing, the drive, geometry, kinematics and the modes the step branches on.
//!
//! Nothing here imports [`crate::run`]: a robot process links the model and steps by it without
//! knowing how a run is configured, measured or recorded.

pub mod apf;
pub mod controller;
pub mod drive;
pub mod gains;
pub mod geometry;
pub mod grid;
pub mod id;
pub mod kinematics;
pub mod law;
pub mod mode;
pub mod neighbours;
pub mod pair;
pub mod params;
pub mod potential;
pub mod rng;
pub mod schedule;
pub mod sensing;
pub mod state;
pub mod step;
