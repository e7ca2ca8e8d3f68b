//! The bridge between hosts as a library: the world's host side ([`home`]), a far host's side
//! ([`far`]), what crosses between them ([`hop`]) and the zenoh session that carries it
//! ([`link`]). `swarm-bridge` is its command line; the tests drive the sides directly, as a
//! rogue peer on the network would.

pub mod far;
pub mod home;
pub mod hop;
pub mod key;
pub mod link;

use std::time::Duration;
use swarm_ipc::wire::service_names::SwarmName;

/// What the world-host bridge needs.
pub struct HomeArgs {
    /// The swarm.
    pub swarm: SwarmName,
    /// Where far hosts connect.
    pub listen: String,
    /// How long to wait for the world's announcement.
    pub wait: Duration,
    /// The key the swarm's bridges share, if they do.
    pub key: Option<key::SharedKey>,
}

/// What a far bridge needs.
pub struct FarArgs {
    /// The swarm.
    pub swarm: SwarmName,
    /// How long to wait for the world's host.
    pub wait: Duration,
    /// The world's host's bridge.
    pub connect: String,
    /// This host's robots, `first..=last`.
    pub robots: (u32, u32),
    /// This host's name.
    pub host: String,
    /// How long to keep this host's agents and reconnect when the link to the world's host is
    /// down (zero: leave at once).
    pub heal: Duration,
    /// The key the swarm's bridges share, if they do.
    pub key: Option<key::SharedKey>,
}

/// How a bridge fails.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// Bad usage (exit 2).
    #[error("{0}")]
    Usage(String),
    /// The world's host refused this host (exit 1).
    #[error("refused by the world's host: {0}")]
    Refused(String),
    /// Anything else at run time (exit 1).
    #[error("{0}")]
    Runtime(String),
    /// The network side.
    #[error(transparent)]
    Link(#[from] link::LinkError),
    /// The local shared-memory side.
    #[error(transparent)]
    Ipc(#[from] swarm_ipc::IpcError),
}

impl BridgeError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            Self::Ipc(e) if e.is_usage() => 2,
            _ => 1,
        }
    }
}
