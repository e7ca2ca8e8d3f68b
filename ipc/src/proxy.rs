//! The ports of a bridge on the world's host: it speaks for robots whose agents run on another
//! host. It holds their names (so the world's kernel check of who speaks for a robot names the
//! bridge), hears ticks, snapshots, admissions and status like an agent and a monitor do, and
//! publishes the far robots' poses and `done`s as their agents would. The world cannot tell a
//! bridged robot from a local one, which is what keeps one lockstep across hosts.

use std::cell::RefCell;
use std::time::Duration;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_common::model::id::{IdVec, RobotId};

use crate::claim::{Claim, ClaimName, Refused};
use crate::doorbell::Doorbell;
use crate::error::{IpcError, Result, port};
use crate::liveness;
use crate::node::{Role, SwarmNode};
use crate::services::{self, Service};
use crate::wire::service_names::SwarmName;
use crate::wire::{
    AdmitMsg, Announcement, ControlMsg, PoseMsg, StatusMsg, TickMsg, Topology, service_names,
};

/// The world-host bridge's ports.
pub struct ProxyPorts {
    announcement: Announcement,
    tick: Subscriber<ipc::Service, TickMsg, ()>,
    snapshot: Subscriber<ipc::Service, [PoseMsg], ()>,
    admit: Subscriber<ipc::Service, AdmitMsg, ()>,
    status: Subscriber<ipc::Service, StatusMsg, ()>,
    /// The pose services (one per shard), for one publisher per far robot.
    pose_service: Vec<services::PubSub<PoseMsg>>,
    /// Each far robot's publisher, as its agent would have one: the world keeps a few samples
    /// per publisher, and binds each robot to its own.
    pose_out: RefCell<IdVec<Option<Publisher<ipc::Service, PoseMsg, ()>>>>,
    /// Each far robot's publisher of its states for the world's checkpoints, made at its first
    /// state: the world holds two samples per publisher, so one for all would lose states.
    state_out: IdVec<services::StateOut>,
    /// The states a resumed run goes on from, for the far hosts' agents (`None`: the run is
    /// not resumed).
    resume_table: Option<Vec<u8>>,
    bell: Doorbell,
    control_out: Publisher<ipc::Service, ControlMsg, ()>,
    /// Dropped last: dropping the node removes the bridge's shared-memory resources.
    node: SwarmNode,
}

impl ProxyPorts {
    /// Attaches to `swarm`'s world, waiting up to `wait` for its announcement. Only a relay run
    /// can be bridged: its agents read one snapshot per tick, which crosses as one message.
    pub fn attach(swarm: &SwarmName, wait: Duration) -> Result<Self> {
        let node = SwarmNode::create(swarm, Role::Bridge)?;
        let announcement = crate::agent::wait_for_announcement(&node, "swarm-bridge", wait)?;
        if node.world_pid() != Some(announcement.world_pid) {
            return Err(IpcError::BadAnnouncement(format!(
                "the announcement names world process {}, which does not hold swarm '{swarm}'",
                announcement.world_pid
            )));
        }
        if announcement.topology != Topology::Relay {
            return Err(IpcError::BadAnnouncement(format!(
                "swarm '{swarm}' runs in the {} topology; a bridge carries the relay only (start the world with --topology relay)",
                announcement.topology.name()
            )));
        }
        let resume_table = match announcement.resume {
            Some(_) => Some(crate::agent::resume_table(&node, &announcement)?),
            None => None,
        };
        Ok(Self {
            resume_table,
            tick: services::open::<TickMsg>(&node, Service::Tick)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to ticks"))?,
            snapshot: services::open_slice::<PoseMsg>(&node, Service::Snapshot)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to snapshots"))?,
            admit: services::open::<AdmitMsg>(&node, Service::Admit)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to admissions"))?,
            status: services::open::<StatusMsg>(&node, Service::Status)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to the status"))?,
            pose_service: (0..service_names::pose_shards(announcement.config.robots.len()))
                .map(|shard| services::open::<PoseMsg>(&node, Service::Pose(shard)))
                .collect::<Result<_>>()?,
            pose_out: RefCell::new(IdVec::from_fn(announcement.config.robots.len(), |_| None)),
            state_out: IdVec::from_fn(announcement.config.robots.len(), |_| {
                services::StateOut::default()
            }),
            bell: node.world_doorbell(announcement.world_pid)?,
            control_out: services::open::<ControlMsg>(&node, Service::Control)?
                .publisher_builder()
                .create()
                .map_err(port("publish control requests"))?,
            announcement,
            node,
        })
    }

    /// The run as the world announced it.
    pub fn announcement(&self) -> &Announcement {
        &self.announcement
    }

    /// The states a resumed run goes on from (a `swarm_common::run::resume::table`), if the run is
    /// resumed: a far host's agents take their robots up from them.
    pub fn resume_table(&self) -> Option<&[u8]> {
        self.resume_table.as_deref()
    }

    /// Whether SIGINT, SIGTERM or SIGHUP arrived.
    pub fn stop_requested(&self) -> bool {
        self.node.stop_requested()
    }

    /// Takes robot `id`'s name for this bridge.
    pub fn claim(&self, id: RobotId) -> std::result::Result<Claim, Refused> {
        let name = ClaimName::agent(self.node.swarm(), id.get())
            .map_err(|e| Refused::Failed(e.to_string()))?;
        Claim::take(&name)
    }

    /// Whether the world's process lives.
    pub fn world_alive(&self) -> bool {
        liveness::process_alive(self.announcement.world_pid)
    }

    /// The newest tick of this session, if one arrived since the last call.
    pub fn latest_tick(&self) -> Result<Option<TickMsg>> {
        let mut latest = None;
        while let Some(s) = self.tick.receive().map_err(port("receive ticks"))? {
            if s.session == self.announcement.session {
                latest = Some(*s);
            }
        }
        Ok(latest)
    }

    /// The newest relay snapshot, if one arrived since the last call. The world publishes it
    /// before the tick that uses it, so after a tick arrived this is that tick's snapshot.
    pub fn latest_snapshot(&self) -> Result<Option<Vec<PoseMsg>>> {
        let mut latest = None;
        while let Some(s) = self.snapshot.receive().map_err(port("receive snapshots"))? {
            latest = Some(s.payload().to_vec());
        }
        Ok(latest)
    }

    /// Admissions of this session since the last call.
    pub fn admissions(&self) -> Result<Vec<AdmitMsg>> {
        let mut out = Vec::new();
        while let Some(s) = self.admit.receive().map_err(port("receive admissions"))? {
            if s.session == self.announcement.session {
                out.push(*s);
            }
        }
        Ok(out)
    }

    /// The world's newest status, if one arrived since the last call.
    pub fn latest_status(&self) -> Option<StatusMsg> {
        let mut latest = None;
        while let Ok(Some(s)) = self.status.receive() {
            if s.session == self.announcement.session {
                latest = Some(*s);
            }
        }
        latest
    }

    /// Publishes a far robot's pose. The bridge holds the robot's name, so its pose says so:
    /// the world checks a pose's pid against the holder the kernel reports.
    pub fn publish_pose(&self, msg: &PoseMsg) -> Result<()> {
        let mut p = *msg;
        p.pid = std::process::id();
        let Some(id) = RobotId::new(p.id) else {
            return Ok(());
        };
        let mut out = self.pose_out.borrow_mut();
        let Some(slot) = out.get_mut(id) else {
            return Ok(());
        };
        if slot.is_none() {
            let Some(service) = self.pose_service.get(service_names::pose_shard_of(id)) else {
                return Ok(());
            };
            *slot = Some(
                service
                    .publisher_builder()
                    .create()
                    .map_err(port("publish a far robot's poses"))?,
            );
        }
        if let Some(publisher) = slot {
            publisher
                .send_copy(p)
                .map_err(port("send a far robot's pose"))?;
        }
        Ok(())
    }

    /// Publishes far robot `id`'s state for a checkpoint (an encoded
    /// `swarm_common::run::resume::RobotCheckpoint`, as its agent sent it on its host), before the
    /// pose and the `done` of the tick that asked for it, as its agent would.
    pub fn publish_state(&self, id: RobotId, state: &[u8]) -> Result<()> {
        match self.state_out.get(id) {
            Some(out) => out.send(&self.node, state),
            None => Ok(()),
        }
    }

    /// Signals `done` for far robot `id`; `answer`: it answers a tick (not a join or an
    /// admission), so it counts on the world's doorbell as a local agent's answer does.
    pub fn signal_done(&self, id: RobotId, answer: bool) {
        self.bell.signal(id, answer);
    }

    /// Passes a far monitor's control request to the world.
    pub fn control(&self, msg: &ControlMsg) -> Result<()> {
        self.control_out
            .send_copy(*msg)
            .map_err(port("send a control request"))?;
        Ok(())
    }
}
