//! What crosses process boundaries between the world, the agents and the monitor: fixed-size
//! `#[repr(C)]` samples (iceoryx2 payload rules: `Copy`, no heap), grouped by direction, and the
//! service names, built in one place.
//! Robot ids travel as plain `u32`s (a sample is plain data) and become
//! [`swarm_common::id::RobotId`]s the moment they are read.

pub mod agent_to_world;
pub mod monitor;
pub mod service_names;
pub mod world_to_agent;

pub use agent_to_world::PoseMsg;
pub use monitor::{ControlMsg, StatusMsg};
pub use world_to_agent::{AdmitMsg, Announcement, BindingMsg, PeerPos, Roster, TickMsg, Topology};

/// Robot ids fit in the roster bit set and in the event ids of the `done` service.
pub const MAX_WIRE_ROBOTS: usize = swarm_common::config::MAX_ROBOTS;
