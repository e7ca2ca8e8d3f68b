//! The swarm's transport, layered the way iceoryx2 itself is: a [`node`] per process (named for
//! its role, with the swarm's signal policy), the swarm's [`services`] (named, sized and
//! created in one place), and typed ports per role: [`world::WorldPorts`],
//! [`agent::AgentPorts`], [`monitor::MonitorPorts`], [`watch::StatusWatch`]. What the samples
//! carry is in [`wire`]. Errors are one typed enum, [`IpcError`].
//!
//! It is *not* the lockstep: when to tick, whom to wait for and whom to evict is the world's;
//! how to step is the model's. This is the only crate that names iceoryx2.
//!
//! ```no_run
//! # fn main() -> Result<(), swarm_ipc::IpcError> {
//! use swarm_ipc::watch::StatusWatch;
//! let mut watch = StatusWatch::new(&"demo".parse()?)?;
//! println!("swarm 'demo' is at tick {}", watch.tick());
//! # Ok(())
//! # }
//! ```

pub mod agent;
pub mod claim;
pub mod clean;
pub mod crash;
pub mod domain;
pub mod doorbell;
pub mod error;
pub mod generation;
pub mod limits;
pub mod liveness;
pub mod monitor;
pub mod node;
pub mod private;
pub mod proxy;
pub mod sender;
pub mod services;
mod stop;
pub mod watch;
pub mod wire;
pub mod world;

pub use error::IpcError;

/// Prepares a binary of the swarm, `program`, to use shared memory: iceoryx2's own logging is
/// silenced unless `IOX2_LOG_LEVEL` asks for it, since the swarm's binaries report failures
/// themselves in one line each, and a segment cut short under the process ends it in one line
/// too ([`crash`]).
pub fn start(program: &'static str) {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Fatal);
    crash::contain(program);
}
