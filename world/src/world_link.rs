//! The world's iceoryx2 ports. The world creates every service of a swarm, with limits sized for
//! its robots plus slack for restarts and monitors; agents and monitors only open them.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::*;
use swarm_common::wire::{
    AdmitMsg, ControlMsg, PoseMsg, StatusMsg, TickMsg, Topology, service_names,
};

/// Maps an iceoryx2 error (which is `Debug` only) to an error saying what failed.
pub fn ipc<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> anyhow::Error + '_ {
    move |e| anyhow!("{what}: {e:?}")
}

fn name(s: &str) -> anyhow::Result<ServiceName> {
    s.try_into().map_err(ipc("invalid service name"))
}

/// The world's ports.
pub struct WorldLink {
    /// Held for the run: dropping the node removes the world's shared-memory resources.
    _node: Node<ipc::Service>,
    stop: Arc<AtomicBool>,
    config_out: Publisher<ipc::Service, [u8], ()>,
    tick_out: Publisher<ipc::Service, TickMsg, ()>,
    wake: Notifier<ipc::Service>,
    done: Listener<ipc::Service>,
    /// Every agent's pose.
    pub poses_in: Subscriber<ipc::Service, PoseMsg, ()>,
    /// The relay topology's snapshot publisher.
    pub snapshot_out: Option<Publisher<ipc::Service, [PoseMsg], ()>>,
    status_out: Publisher<ipc::Service, StatusMsg, ()>,
    pose_service:
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, PoseMsg, ()>,
    admit_out: Publisher<ipc::Service, AdmitMsg, ()>,
    control_in: Subscriber<ipc::Service, ControlMsg, ()>,
}

/// Every service name of one swarm.
struct Names {
    config: ServiceName,
    tick: ServiceName,
    wake: ServiceName,
    done: ServiceName,
    pose: ServiceName,
    snapshot: ServiceName,
    status: ServiceName,
    control: ServiceName,
    admit: ServiceName,
}

impl Names {
    fn of(swarm: &str) -> anyhow::Result<Self> {
        Ok(Self {
            config: name(&service_names::config(swarm))?,
            tick: name(&service_names::tick(swarm))?,
            wake: name(&service_names::wake(swarm))?,
            done: name(&service_names::done(swarm))?,
            pose: name(&service_names::pose(swarm))?,
            snapshot: name(&service_names::snapshot(swarm))?,
            status: name(&service_names::status(swarm))?,
            control: name(&service_names::control(swarm))?,
            admit: name(&service_names::admit(swarm))?,
        })
    }
}

/// How many monitors may attach at once.
const MONITORS: usize = 8;

/// Port and node limits of every service of one swarm.
#[derive(Clone, Copy)]
struct Limits {
    ports: usize,
    nodes: usize,
}

impl Limits {
    fn pubsub<T: std::fmt::Debug + IceoryxSend + ?Sized>(
        self,
        node: &Node<ipc::Service>,
        service: &ServiceName,
        publishers: usize,
        buffer: usize,
    ) -> iceoryx2::service::builder::publish_subscribe::Builder<T, (), ipc::Service> {
        node.service_builder(service)
            .publish_subscribe::<T>()
            .max_publishers(publishers)
            .max_subscribers(self.ports + MONITORS)
            .max_nodes(self.nodes)
            .history_size(1)
            .subscriber_max_buffer_size(buffer)
    }
}

/// Creates one service, retrying while a crashed world's agents still hold it: they exit within
/// a second of noticing (DESIGN.md §4.6).
fn create<S, E: std::fmt::Debug>(
    swarm: &str,
    what: &str,
    mut attempt: impl FnMut() -> Result<S, E>,
) -> anyhow::Result<S> {
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        match attempt() {
            Ok(s) => return Ok(s),
            Err(e) if format!("{e:?}") == "AlreadyExists" && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) if format!("{e:?}") == "AlreadyExists" => bail!(
                "swarm '{swarm}' is still in use: its {what} service exists and the processes holding it did not exit"
            ),
            Err(e) => bail!("cannot create the {what} service of swarm '{swarm}': {e:?}"),
        }
    }
}

impl WorldLink {
    /// Creates the world's node and every service of `swarm`, and announces the run.
    // One service after another, each with its limits in view; split, they would scatter.
    #[allow(clippy::too_many_lines)]
    pub fn create(
        swarm: &str,
        robots: usize,
        announcement: &[u8],
        topology: Topology,
    ) -> anyhow::Result<Self> {
        let stop = stop_flag()?;
        let node = world_node(swarm)?;
        // Slack for agents restarting before their dead predecessors are cleaned up, and for
        // monitors attaching.
        let slack = 4 + robots / 8;
        let limits = Limits {
            ports: robots + slack,
            nodes: robots + slack + MONITORS,
        };
        let names = Names::of(swarm)?;
        let config = create(swarm, "config", || {
            limits.pubsub::<[u8]>(&node, &names.config, 1, 1).create()
        })?;
        let tick = create(swarm, "tick", || {
            limits.pubsub::<TickMsg>(&node, &names.tick, 1, 2).create()
        })?;
        let wake = create(swarm, "wake", || {
            node.service_builder(&names.wake)
                .event()
                .max_notifiers(2)
                .max_listeners(limits.ports + 4)
                .max_nodes(limits.nodes)
                .create()
        })?;
        let done = create(swarm, "done", || {
            node.service_builder(&names.done)
                .event()
                .max_notifiers(limits.ports)
                .max_listeners(2)
                .event_id_max_value(robots + 1)
                .max_nodes(limits.nodes)
                .create()
        })?;
        let pose = create(swarm, "pose", || {
            limits
                // No history (it costs the lockstep ~5% at 16 robots): agents send their last
                // pose again while the ticks stop, for monitors that attach to a paused swarm.
                .pubsub::<PoseMsg>(&node, &names.pose, limits.ports, 4)
                .history_size(0)
                .create()
        })?;
        let status = create(swarm, "status", || {
            limits
                .pubsub::<StatusMsg>(&node, &names.status, 1, 2)
                .create()
        })?;
        let control = create(swarm, "control", || {
            limits
                .pubsub::<ControlMsg>(&node, &names.control, MONITORS, 8)
                .history_size(0)
                .create()
        })?;
        let admit = create(swarm, "admit", || {
            limits
                .pubsub::<AdmitMsg>(&node, &names.admit, 1, 4)
                .history_size(0)
                .create()
        })?;
        let snapshot_out = if topology == Topology::Relay {
            let snap = create(swarm, "snapshot", || {
                limits
                    .pubsub::<[PoseMsg]>(&node, &names.snapshot, 1, 2)
                    .create()
            })?;
            let p = snap
                .publisher_builder()
                .initial_max_slice_len(robots)
                .create();
            Some(p.map_err(ipc("cannot create the snapshot publisher"))?)
        } else {
            None
        };
        let config_out = config
            .publisher_builder()
            .initial_max_slice_len(announcement.len())
            .create()
            .map_err(ipc("cannot create the config publisher"))?;
        announce(&config_out, announcement)?;
        Ok(Self {
            tick_out: tick
                .publisher_builder()
                .create()
                .map_err(ipc("cannot create the tick publisher"))?,
            wake: wake
                .notifier_builder()
                .create()
                .map_err(ipc("cannot create the wake notifier"))?,
            done: done
                .listener_builder()
                .create()
                .map_err(ipc("cannot create the done listener"))?,
            poses_in: pose
                .subscriber_builder()
                .buffer_size(4)
                .create()
                .map_err(ipc("cannot subscribe to poses"))?,
            pose_service: pose,
            status_out: status
                .publisher_builder()
                .create()
                .map_err(ipc("cannot create the status publisher"))?,
            control_in: control
                .subscriber_builder()
                .create()
                .map_err(ipc("cannot subscribe to control requests"))?,
            admit_out: admit
                .publisher_builder()
                .create()
                .map_err(ipc("cannot create the admit publisher"))?,
            _node: node,
            stop,
            config_out,
            snapshot_out,
        })
    }

    /// Whether SIGINT or SIGTERM arrived.
    pub fn termination_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Lets late subscribers of the announcement receive it (history goes out on the
    /// publisher's connection updates).
    pub fn serve_announcement(&self) {
        let _ = self.config_out.update_connections();
    }

    /// Publishes a tick and wakes the agents.
    pub fn tick(&self, msg: &TickMsg) -> anyhow::Result<()> {
        self.tick_out
            .loan_uninit()
            .map_err(ipc("cannot loan a tick"))?
            .write_payload(*msg)
            .send()
            .map_err(ipc("cannot send the tick"))?;
        self.wake.notify().map_err(ipc("cannot wake the agents"))?;
        Ok(())
    }

    /// A publisher on the pose service, for a world that speaks for its robots (replay).
    pub fn pose_publisher(&self) -> anyhow::Result<Publisher<ipc::Service, PoseMsg, ()>> {
        self.pose_service
            .publisher_builder()
            .create()
            .map_err(ipc("cannot create a pose publisher"))
    }

    /// Tells a restarted agent it is admitted, and where it resumes.
    pub fn admit(&self, msg: &AdmitMsg) -> anyhow::Result<()> {
        self.admit_out
            .loan_uninit()
            .map_err(ipc("cannot loan an admission"))?
            .write_payload(*msg)
            .send()
            .map_err(ipc("cannot send the admission"))?;
        // The newcomer sleeps in its wait for ticks; wake everyone (the others find no new
        // tick and go back to sleep).
        self.wake.notify().map_err(ipc("cannot wake the agents"))?;
        Ok(())
    }

    /// Publishes the world's status for monitors.
    pub fn status(&self, msg: &StatusMsg) {
        // A monitor is a guest: failing to inform it never fails the run.
        if let Ok(s) = self.status_out.loan_uninit() {
            let _ = s.write_payload(*msg).send();
        }
        let _ = self.status_out.update_connections();
    }

    /// Control requests from monitors since the last call.
    pub fn controls(&self) -> Vec<ControlMsg> {
        let mut out = Vec::new();
        while let Ok(Some(s)) = self.control_in.receive() {
            out.push(*s);
        }
        out
    }

    /// Publishes the relay snapshot (no-op in the mesh).
    pub fn snapshot(&self, poses: &[PoseMsg]) -> anyhow::Result<()> {
        if let Some(p) = &self.snapshot_out {
            p.loan_slice_uninit(poses.len())
                .map_err(ipc("cannot loan a snapshot"))?
                .write_from_slice(poses)
                .send()
                .map_err(ipc("cannot send the snapshot"))?;
        }
        Ok(())
    }

    /// Blocks until an agent signals or `timeout` passes (returns may be spurious), calling
    /// `on` with the id of every robot that signalled.
    pub fn wait_done(&self, timeout: Duration, mut on: impl FnMut(u32)) -> anyhow::Result<()> {
        match self
            .done
            .timed_wait(|a| on(u32::try_from(a.id.as_value()).unwrap_or(0)), timeout)
        {
            // A signal interrupting the wait is a spurious wake-up; a stop request is a flag.
            Err(e) if format!("{e:?}").contains("Interrupt") => Ok(()),
            r => r.map(|_| ()).map_err(ipc("cannot wait for agents")),
        }
    }
}

/// The pid of a live world node of `swarm`, other than `node` itself.
fn live_world(node: &Node<ipc::Service>, swarm: &str) -> anyhow::Result<Option<u32>> {
    let wanted = service_names::world_node(swarm);
    let mut found = None;
    Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::Alive(view) = &state
            && view.id() != node.id()
            && let Some(d) = view.details()
            && d.name().as_str() == wanted
        {
            found = Some(u32::try_from(d.process_id().value()).unwrap_or(0));
        }
        CallbackProgression::Continue
    })
    .map_err(ipc("cannot list nodes"))?;
    Ok(found)
}

fn announce(out: &Publisher<ipc::Service, [u8], ()>, announcement: &[u8]) -> anyhow::Result<()> {
    out.loan_slice_uninit(announcement.len())
        .map_err(ipc("cannot loan the announcement"))?
        .write_from_slice(announcement)
        .send()
        .map_err(ipc("cannot send the announcement"))?;
    Ok(())
}

/// A flag set by SIGINT and SIGTERM. iceoryx2's own signal handling is off: its
/// `termination_requested` consumes the signal, so any library call could swallow a Ctrl-C.
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .map_err(|e| anyhow!("cannot handle signal {sig}: {e}"))?;
    }
    Ok(flag)
}

/// The world's node, refusing a swarm name that a live world already uses.
fn world_node(swarm: &str) -> anyhow::Result<Node<ipc::Service>> {
    let name: NodeName = service_names::world_node(swarm)
        .as_str()
        .try_into()
        .map_err(ipc("invalid node name"))?;
    let node = NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(ipc("cannot create the world's iceoryx2 node"))?;
    if let Some(pid) = live_world(&node, swarm)? {
        bail!(
            "swarm '{swarm}' is already in use by a running world (pid {pid}); pick another --swarm name"
        );
    }
    Ok(node)
}
