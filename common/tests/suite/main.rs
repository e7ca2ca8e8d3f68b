//! The model's and the simulator's tests that need whole runs, one module a subject, linked
//! as one binary: checkpoints, the golden trajectories, heterogeneous swarms, limits and scale.

mod checkpoint;
mod golden;
mod heterogeneous;
mod limits;
mod scale;
