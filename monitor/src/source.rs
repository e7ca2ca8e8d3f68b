//! Where the monitor's data comes from: the swarm's services, opened read-only (plus the control
//! request publisher). It never creates a service and never blocks: subscribers overflow
//! safely, so a slow or frozen monitor costs the swarm nothing. When the world finishes or dies
//! the monitor lets go of every port at once (a held port would keep the old services alive and
//! keep the next world off the name) and looks for the next world.

use std::time::{Duration, Instant};

use anyhow::anyhow;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_common::wire::monitor::control;
use swarm_common::wire::{Announcement, ControlMsg, PoseMsg, StatusMsg, TickMsg, service_names};

use crate::app::{App, Request, WorldState};

/// How often the monitor looks for a world when it has none.
const RETRY: Duration = Duration::from_millis(250);

/// The ports of an attached monitor.
struct Ports {
    session: Option<u64>,
    world_pid: u32,
    config: Subscriber<ipc::Service, [u8], ()>,
    status: Subscriber<ipc::Service, StatusMsg, ()>,
    poses: Subscriber<ipc::Service, PoseMsg, ()>,
    ticks: Subscriber<ipc::Service, TickMsg, ()>,
    control: Publisher<ipc::Service, ControlMsg, ()>,
}

/// The monitor's link to one swarm name, across worlds.
pub struct Source {
    node: Node<ipc::Service>,
    swarm: String,
    ports: Option<Ports>,
    last_try: Option<Instant>,
}

fn ipc<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> anyhow::Error + '_ {
    move |e| anyhow!("{what}: {e:?}")
}

impl Source {
    /// A source for `swarm`; attaches when a world appears.
    pub fn new(swarm: &str) -> anyhow::Result<Self> {
        service_names::validate(swarm)?;
        let name: NodeName = service_names::monitor_node(swarm)
            .as_str()
            .try_into()
            .map_err(ipc("invalid node name"))?;
        let node = NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc("cannot create the monitor's iceoryx2 node"))?;
        Ok(Self {
            node,
            swarm: swarm.to_owned(),
            ports: None,
            last_try: None,
        })
    }

    fn open(&self) -> Option<Ports> {
        let svc = |name: String| ServiceName::new(&name).ok();
        let node = &self.node;
        let config = node
            .service_builder(&svc(service_names::config(&self.swarm))?)
            .publish_subscribe::<[u8]>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let status = node
            .service_builder(&svc(service_names::status(&self.swarm))?)
            .publish_subscribe::<StatusMsg>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let poses = node
            .service_builder(&svc(service_names::pose(&self.swarm))?)
            .publish_subscribe::<PoseMsg>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let ticks = node
            .service_builder(&svc(service_names::tick(&self.swarm))?)
            .publish_subscribe::<TickMsg>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let control = node
            .service_builder(&svc(service_names::control(&self.swarm))?)
            .publish_subscribe::<ControlMsg>()
            .open()
            .ok()?
            .publisher_builder()
            .create()
            .ok()?;
        Some(Ports {
            session: None,
            world_pid: 0,
            config,
            status,
            poses,
            ticks,
            control,
        })
    }

    /// Takes everything that arrived into `app`; never blocks.
    pub fn poll(&mut self, app: &mut App) {
        if self.ports.is_none() {
            if self.last_try.is_some_and(|t| t.elapsed() < RETRY) {
                return;
            }
            self.last_try = Some(Instant::now());
            self.ports = self.open();
        }
        let Some(ports) = &mut self.ports else { return };
        while let Ok(Some(s)) = ports.config.receive() {
            if let Ok(a) = Announcement::from_bytes(s.payload())
                && ports.session != Some(a.session)
            {
                ports.session = Some(a.session);
                ports.world_pid = a.world_pid;
                app.attach(a);
            }
        }
        if ports.session.is_none() {
            return;
        }
        while let Ok(Some(s)) = ports.status.receive() {
            app.ingest_status(&s);
        }
        while let Ok(Some(s)) = ports.poses.receive() {
            app.ingest_pose(&s);
        }
        while let Ok(Some(t)) = ports.ticks.receive() {
            app.ingest_tick(&t);
        }
        let gone = !process_alive(ports.world_pid);
        if gone || app.state == WorldState::Finished {
            if gone {
                app.state = WorldState::Gone;
            }
            // Let go of the old world's services so the next world can have the name.
            self.ports = None;
            self.last_try = Some(Instant::now());
        }
    }

    /// Sends a request to the attached world, if any.
    pub fn send(&self, request: Request) {
        let Some(ports) = &self.ports else { return };
        let Some(session) = ports.session else { return };
        let (command, rate_hz) = match request {
            Request::Pause => (control::PAUSE, 0.0),
            Request::Resume => (control::RESUME, 0.0),
            Request::SetRate(r) => (control::SET_RATE, r),
            Request::Stop => (control::STOP, 0.0),
        };
        let msg = ControlMsg {
            session,
            command,
            reserved: 0,
            rate_hz,
        };
        if let Ok(s) = ports.control.loan_uninit() {
            let _ = s.write_payload(msg).send();
        }
    }
}

/// Whether `pid` is a live process (not a zombie).
fn process_alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .is_ok_and(|s| swarm_common::procstat::alive(&s))
}
