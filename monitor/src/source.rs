//! Where the monitor's data comes from: the swarm's services through the monitor's ports
//! ([`swarm_ipc::monitor::MonitorPorts`]). When the world finishes or dies the monitor lets go
//! of every port at once (a held port would keep the old services alive and keep the next
//! world off the name) and looks for the next world.

use std::time::{Duration, Instant};

use swarm_ipc::liveness::process_alive;
use swarm_ipc::monitor::{MonitorPorts, MonitorSink};
use swarm_ipc::node::{Role, SwarmNode};
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{self, Announcement, ControlMsg, EventMsg, PoseMsg, StatusMsg, TickMsg};

use crate::app::{App, Request, WorldState};

/// How often the monitor looks for a world when it has none.
const RETRY: Duration = Duration::from_millis(250);

/// The ports of an attached monitor, and the world they belong to.
struct Attached {
    ports: MonitorPorts,
    session: Option<u64>,
    world_pid: u32,
}

/// The monitor's link to one swarm name, across worlds.
pub struct Source {
    attached: Option<Attached>,
    last_try: Option<Instant>,
    node: SwarmNode,
}

/// What a front end keeps of a swarm: the monitor's [`App`], or another viewer's state. The
/// [`Source`] attaches it to each world in turn.
pub trait View: MonitorSink {
    /// Whether the run it watches has said it finished.
    fn is_finished(&self) -> bool;
    /// The world's process is gone without saying it finished.
    fn world_gone(&mut self);
}

impl View for App {
    fn is_finished(&self) -> bool {
        self.state == WorldState::Finished
    }

    fn world_gone(&mut self) {
        self.state = WorldState::Gone;
    }
}

impl MonitorSink for App {
    fn announcement(&mut self, a: Announcement) {
        self.attach(a);
    }

    fn status(&mut self, s: &StatusMsg) {
        self.ingest_status(s);
    }

    fn pose(&mut self, p: &PoseMsg) {
        self.ingest_pose(p);
    }

    fn tick(&mut self, t: &TickMsg) {
        self.ingest_tick(t);
    }

    fn event(&mut self, e: &EventMsg) {
        self.ingest_event(e);
    }
}

impl Source {
    /// A source for `swarm`; attaches when a world appears.
    pub fn new(swarm: &SwarmName) -> anyhow::Result<Self> {
        Ok(Self {
            node: SwarmNode::create(swarm, Role::Monitor)?,
            attached: None,
            last_try: None,
        })
    }

    /// Takes everything that arrived into `app`; never blocks.
    pub fn poll(&mut self, app: &mut impl View) {
        if self.attached.is_none() {
            if self.last_try.is_some_and(|t| t.elapsed() < RETRY) {
                return;
            }
            self.last_try = Some(Instant::now());
            // Only a live world's services: a dead world's linger until they are cleaned, and a
            // monitor that opened them again would keep them alive, and the next world (which
            // removes them as it starts) off the name.
            if self.node.world_pid().is_none() {
                return;
            }
            self.attached = MonitorPorts::open(&self.node).ok().map(|ports| Attached {
                ports,
                session: None,
                world_pid: 0,
            });
        }
        let Some(at) = &mut self.attached else { return };
        at.ports.announcements(&self.node, |a| {
            if at.session != Some(a.session) {
                at.session = Some(a.session);
                at.world_pid = a.world_pid;
                app.announcement(a);
            }
        });
        if at.session.is_none() {
            return;
        }
        at.ports.drain(app);
        let gone = !process_alive(at.world_pid);
        if gone || app.is_finished() {
            // A world that said it finished and then exited is finished, not gone.
            if gone && !app.is_finished() {
                app.world_gone();
            }
            // Let go of the old world's services so the next world can have the name.
            self.attached = None;
            self.last_try = Some(Instant::now());
        }
    }

    /// Sends a request to the attached world, if any.
    pub fn send(&self, request: Request) {
        let Some(at) = &self.attached else { return };
        let Some(session) = at.session else { return };
        let (command, rate_hz) = match request {
            Request::Pause => (wire::Request::Pause.code(), 0.0),
            Request::Resume => (wire::Request::Resume.code(), 0.0),
            Request::SetRate(r) => (wire::Request::SetRate.code(), r),
            Request::Stop => (wire::Request::Stop.code(), 0.0),
        };
        at.ports.send(&ControlMsg {
            session,
            command,
            reserved: 0,
            rate_hz,
        });
    }
}
