//! Agent → world, peers and monitor: the pose sample each agent publishes every step.

use iceoryx2::prelude::ZeroCopySend;
use swarm_common::model::controller::Velocity;
use swarm_common::model::potential::Separation;
use swarm_common::model::state::{Behaviour, Command, Pose, RobotState};

/// Bits of [`PoseMsg::flags`].
pub mod flags {
    /// The command was sampled at this step (else held).
    pub const SAMPLED: u8 = 1;
    /// `nearest`/`farthest` are valid (the robot had peers).
    pub const HAS_SEPARATION: u8 = 2;
    /// The agent could not step: a peer's pose was missing or for the wrong step.
    /// The pose is the unchanged previous one and must not be used.
    pub const PEER_FAULT: u8 = 4;
    /// A join request: the agent's first pose (step 0 before the run, or a restart asking to
    /// be admitted again).
    pub const JOIN: u8 = 8;
    /// The agent's answer to an admission: its resume pose for the admission tick.
    pub const ADMITTED: u8 = 16;
    /// A bridge's report, in the name of a robot on another host: its agent died there. The
    /// pose carries no state; see [`super::PoseMsg::gone`].
    pub const GONE: u8 = 32;
    /// With [`GONE`]: the whole host is lost (its bridge or the connection to it).
    pub const HOST_LOST: u8 = 64;
}

/// Longest host name a bridge's report carries.
pub const MAX_HOST_NAME: usize = 32;

/// One robot's pose at one step, with what it decided and its own counters. (Serde too: a
/// multi-process checkpoint keeps every robot's last pose.)
#[repr(C)]
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    ZeroCopySend,
    bincode::Encode,
    bincode::Decode,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct PoseMsg {
    /// The world's session this pose belongs to.
    pub session: u64,
    /// The step of `x, y, theta`.
    pub step: u64,
    /// Robot id.
    pub id: u32,
    /// Process id of the agent.
    pub pid: u32,
    /// [`Behaviour::index`] of the command that moved the robot to this step.
    pub behaviour: u8,
    /// [`flags`].
    pub flags: u8,
    /// Padding, zero.
    pub reserved: [u8; 6],
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians.
    pub theta: f64,
    /// Linear velocity of that command, m/s.
    pub v: f64,
    /// Angular velocity of that command, rad/s.
    pub omega: f64,
    /// Nearest peer at step `step − 1`, metres.
    pub nearest: f64,
    /// Farthest peer at step `step − 1`, metres.
    pub farthest: f64,
    /// The agent's own BSRT counts, indexed by [`Behaviour::index`].
    pub bsrt: [u64; 4],
    /// The agent's own behaviour switch count.
    pub switches: u64,
    /// The name of the law the robot steers by (UTF-8, at most [`MAX_LAW_NAME`] bytes,
    /// zero-padded): a robot with a law of its own says which, in every pose, so that a world
    /// or a monitor that attaches at any time learns it.
    pub law: [u8; MAX_LAW_NAME],
}

/// Longest law name a pose carries.
pub const MAX_LAW_NAME: usize = 16;

// The size the documents give, and what every reader of a pose service copies: kept in sight.
const _: () = assert!(std::mem::size_of::<PoseMsg>() == 144);

/// `text` cut to at most `N` bytes on a character boundary, zero-padded.
fn packed<const N: usize>(text: &str) -> [u8; N] {
    let mut out = [0u8; N];
    let mut cut = text.len().min(N);
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    out[..cut].copy_from_slice(&text.as_bytes()[..cut]);
    out
}

/// The text of zero-padded UTF-8 `bytes` (a forged name reads as what it holds, lossily).
fn unpacked(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

impl PoseMsg {
    /// Whether this pose is at `other`'s place, to the bit.
    pub fn same_place(&self, other: &Pose) -> bool {
        (self.x.to_bits(), self.y.to_bits(), self.theta.to_bits())
            == (other.x.to_bits(), other.y.to_bits(), other.theta.to_bits())
    }

    /// The robot state this pose describes.
    pub fn state(&self) -> RobotState {
        RobotState {
            pose: Pose {
                x: self.x,
                y: self.y,
                theta: self.theta,
            },
            command: Command {
                behaviour: self.behaviour(),
                v: self.v,
                omega: self.omega,
            },
            // What the robot drove is not on the wire: a resumed robot takes it to be its
            // command (exact without a first-order response, `tau_s`).
            driven: Velocity {
                v: self.v,
                omega: self.omega,
            },
        }
    }

    /// The behaviour (an unknown index reads as free action).
    pub fn behaviour(&self) -> Behaviour {
        Behaviour::from_index(self.behaviour).unwrap_or(Behaviour::Free)
    }

    /// The separations at the previous step, if the robot had peers.
    pub fn separation(&self) -> Option<Separation> {
        (self.flags & flags::HAS_SEPARATION != 0).then_some(Separation {
            nearest: self.nearest,
            farthest: self.farthest,
        })
    }

    /// A bridge's report that robot `id`'s agent on host `host` is gone (`host_lost`: with the
    /// whole host), answering the tick to `step`. A report has no state, so its counter words
    /// carry the host's name (UTF-8, at most [`MAX_HOST_NAME`] bytes, zero-padded).
    pub fn gone(
        id: u32,
        step: u64,
        (session, pid): (u64, u32),
        host: &str,
        host_lost: bool,
    ) -> Self {
        let name: [u8; MAX_HOST_NAME] = packed(host);
        let mut bsrt = [0u64; 4];
        for (w, chunk) in bsrt.iter_mut().zip(name.chunks_exact(8)) {
            *w = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
        }
        Self {
            session,
            step,
            id,
            pid,
            flags: flags::GONE | if host_lost { flags::HOST_LOST } else { 0 },
            bsrt,
            ..Self::default()
        }
    }

    /// The host named by a [`flags::GONE`] report.
    pub fn gone_host(&self) -> String {
        let bytes: Vec<u8> = self.bsrt.iter().flat_map(|w| w.to_le_bytes()).collect();
        unpacked(&bytes)
    }

    /// The name of the law the robot steers by, as its agent says it (empty from a sender that
    /// does not say).
    pub fn law_name(&self) -> String {
        unpacked(&self.law)
    }

    /// `name` as the [`Self::law`] field holds it.
    pub fn law_field(name: &str) -> [u8; MAX_LAW_NAME] {
        packed(name)
    }

    /// Whether every number is finite (rogue data is not).
    pub fn is_finite(&self) -> bool {
        [self.x, self.y, self.theta, self.v, self.omega]
            .iter()
            .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_law_name_is_cut_on_a_character_boundary() {
        let p = PoseMsg {
            law: PoseMsg::law_field("boids"),
            ..PoseMsg::default()
        };
        assert_eq!(p.law_name(), "boids");
        let long = PoseMsg {
            law: PoseMsg::law_field(&"é".repeat(10)),
            ..PoseMsg::default()
        };
        assert_eq!(long.law_name(), "é".repeat(8));
    }

    #[test]
    fn a_gone_report_names_its_host() {
        let p = PoseMsg::gone(5, 40, (9, 100), "lab-pc-2", true);
        assert_eq!(p.gone_host(), "lab-pc-2");
        assert_eq!(p.flags, flags::GONE | flags::HOST_LOST);
        let long = "ü".repeat(40);
        assert_eq!(
            PoseMsg::gone(5, 40, (9, 100), &long, false).gone_host(),
            "ü".repeat(16)
        );
    }
}
