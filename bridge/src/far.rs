//! The bridge on a far host. To the agents of its host it is their world: it takes the world's
//! name in the host's domain, republishes the run's announcement (naming itself, the process
//! they watch), each snapshot and tick, and admissions; it passes up their poses, their `done`s
//! (after the poses), its monitors' requests, and the deaths of its agents, which it watches.
//! When the world is gone it leaves, and its agents follow within a second. When only the link
//! is down it keeps its agents and reconnects for its heal period: once the link is back it
//! introduces itself again, and its robots, evicted meanwhile, ask to join at a tick boundary.

use std::time::{Duration, Instant};

use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::run::resume::RobotCheckpoint;
use swarm_ipc::liveness;
use swarm_ipc::wire::{Announcement, RunState, StatusMsg, Topology};
use swarm_ipc::world::{PosePublisher, WorldPorts};

use crate::hop::{Down, PROTOCOL, Up};
use crate::link::{Link, Side};
use crate::{BridgeError, FarArgs};

/// How long the bridge waits on the network before it looks at its agents again (it polls, at
/// the cost of some CPU: a socket timeout shorter than a scheduler tick is rounded up to one).
const POLL: Duration = Duration::from_micros(50);

/// How often the agents' processes are looked at.
const LIVENESS_POLL: Duration = Duration::from_millis(2);

/// How long, after the run's last tick, the agents have to exit before the bridge leaves.
const LINGER: Duration = Duration::from_secs(3);

/// How often a bridge whose link is down introduces itself again (and tells its monitors).
const REHELLO: Duration = Duration::from_millis(500);

/// Runs a far bridge until the run ends, it is stopped, or the world's host is gone.
pub fn run(args: &FarArgs) -> Result<(), BridgeError> {
    let link = Link::open(
        &Side::Connect(args.connect.clone()),
        &args.swarm,
        &args.host,
        args.wait,
    )?
    .with_key(args.key.clone());
    let (announcement, resume) = match hello(&link, args) {
        Ok(a) => a,
        Err(e) => {
            link.close();
            return Err(e);
        }
    };
    let result = serve(&link, args, &announcement, resume.as_deref());
    link.close();
    result
}

/// Introduces this host until the world's host answers; returns the run's announcement and,
/// for a resumed run, the states it goes on from.
fn hello(link: &Link, args: &FarArgs) -> Result<(Announcement, Option<Vec<u8>>), BridgeError> {
    let deadline = Instant::now() + args.wait;
    let mut asked: Option<Instant> = None;
    loop {
        if asked.is_none_or(|at| at.elapsed() >= REHELLO) {
            link.send(&mut vec![introduction(args, None)])?;
            asked = Some(Instant::now());
        }
        if let Some((_, batch)) = link.recv::<Down>(Duration::from_millis(20))? {
            for d in batch {
                match d {
                    Down::Welcome {
                        host,
                        announcement,
                        resume,
                    } if host == args.host => {
                        let a = Announcement::from_bytes(&announcement).map_err(|why| {
                            BridgeError::Runtime(format!(
                                "the world's host sent an announcement this bridge cannot use: {why}"
                            ))
                        })?;
                        if a.resume.is_some() != resume.is_some() {
                            return Err(BridgeError::Runtime(
                                "the world's host sent a resumed run without its states, or states without a resumed run".into(),
                            ));
                        }
                        return Ok((a, resume));
                    }
                    Down::Refused { host, reason } if host == args.host => {
                        return Err(BridgeError::Refused(reason));
                    }
                    _ => {}
                }
            }
        }
        if Instant::now() >= deadline {
            return Err(BridgeError::Runtime(format!(
                "no bridge of swarm '{}' answered at {} within {:.1} s",
                args.swarm,
                args.connect,
                args.wait.as_secs_f64()
            )));
        }
    }
}

/// This host's hello: `session` is the run it served, when it comes back.
fn introduction(args: &FarArgs, session: Option<u64>) -> Up {
    Up::Hello {
        protocol: PROTOCOL,
        host: args.host.clone(),
        first: args.robots.0,
        last: args.robots.1,
        session,
    }
}

/// A far bridge at work: the world's ports of its host, its agents, what goes up.
struct Far<'a> {
    link: &'a Link,
    args: &'a FarArgs,
    session: u64,
    /// One publisher per robot of the other hosts, as their agents have: a monitor keeps a few
    /// samples per publisher. Before the ports: a publisher keeps the node alive, and the node
    /// must be gone when the ports go (the last process of the swarm removes what is left).
    others: IdVec<Option<PosePublisher>>,
    ports: WorldPorts,
    first: u32,
    last: u32,
    /// Each local robot's agent process, once the kernel confirmed it holds the robot's name.
    pids: IdVec<u32>,
    up: Vec<Up>,
    /// Per local robot: a pose went up since its last `done` did, and a `done` waits for one.
    posed: IdVec<bool>,
    done_waiting: IdVec<bool>,
    ended: Option<Instant>,
    /// Since when the link is down, while it is.
    away: Option<Instant>,
    /// When this bridge last introduced itself while away (`None`: not yet).
    asked: Option<Instant>,
    /// The world's last status, shown to this host's monitors as "link down" while away.
    status: StatusMsg,
}

fn serve(
    link: &Link,
    args: &FarArgs,
    world: &Announcement,
    resume: Option<&[u8]>,
) -> Result<(), BridgeError> {
    let n = world.config.robots.len();
    if args.robots.1 as usize > n {
        return Err(BridgeError::Refused(format!(
            "robots {}-{} are not robots of this run (1-{n})",
            args.robots.0, args.robots.1
        )));
    }
    // To its agents this bridge is the world: the announcement names it. Their states cross to
    // the world's checkpoints, and a resumed run's come down with the welcome, so that agents
    // started on this host for a resumed run take their robots up from its checkpoint. They do
    // not wait for a resumed run when this bridge goes (`checkpoint_every` 0): a far host that
    // is lost comes back with new agents, as it always has.
    let mine = Announcement {
        world_pid: std::process::id(),
        checkpoint_every: 0,
        ..world.clone()
    };
    let mut ports = WorldPorts::create(&args.swarm, n, &mine.to_bytes(), Topology::Relay)?;
    if let Some(table) = resume {
        ports.offer_resume(table)?;
    }
    swarm_common::eline!(
        "swarm-bridge: host '{}' carries robots {}-{} of swarm '{}' (session {})",
        args.host,
        args.robots.0,
        args.robots.1,
        args.swarm,
        world.session
    );
    let mut far = Far {
        link,
        args,
        session: world.session,
        ports,
        others: IdVec::from_fn(n, |_| None),
        first: args.robots.0,
        last: args.robots.1,
        pids: IdVec::filled(n, 0),
        up: Vec::new(),
        posed: IdVec::filled(n, false),
        done_waiting: IdVec::filled(n, false),
        ended: None,
        away: None,
        asked: None,
        status: StatusMsg {
            session: world.session,
            robots: u32::try_from(n).unwrap_or(u32::MAX),
            ..StatusMsg::default()
        },
    };
    far.serve()
}

impl Far<'_> {
    fn has(&self, raw: u32) -> bool {
        (self.first..=self.last).contains(&raw)
    }

    fn serve(&mut self) -> Result<(), BridgeError> {
        let mut looked = Instant::now();
        loop {
            if self.ports.stop_requested() {
                return Ok(());
            }
            if let Some(at) = self.ended {
                let running = self
                    .pids
                    .values()
                    .iter()
                    .any(|&p| p != 0 && liveness::process_alive(p));
                if !running || at.elapsed() > LINGER {
                    return Ok(());
                }
            }
            self.ports.serve_announcement();
            // The one wait of the loop: on the network, which wakes within microseconds.
            let mut wait = POLL;
            while let Some((_, batch)) = self.link.recv::<Down>(wait)? {
                for d in batch {
                    self.take(d)?;
                }
                wait = Duration::ZERO;
            }
            self.hear_agents()?;
            if looked.elapsed() >= LIVENESS_POLL {
                looked = Instant::now();
                self.watch_agents();
            }
            self.link.send(&mut self.up)?;
            for (name, present) in self.link.presence() {
                if name == "world" && !present && self.ended.is_none() {
                    self.link_lost()?;
                }
            }
            self.while_away()?;
        }
    }

    /// The world's host went out of reach (its bridge died, or the link is cut): keep the
    /// agents and wait for the link, unless there is no heal period.
    fn link_lost(&mut self) -> Result<(), BridgeError> {
        if self.args.heal.is_zero() {
            return Err(BridgeError::Runtime(format!(
                "the world's host of swarm '{}' is gone; this host's agents stop",
                self.args.swarm
            )));
        }
        if self.away.is_none() {
            swarm_common::eline!(
                "swarm-bridge: host '{}': the link to the world's host is down; its agents wait, and the bridge reconnects for up to {:.0} s",
                self.args.host,
                self.args.heal.as_secs_f64()
            );
            self.away = Some(Instant::now());
            // What was on its way is lost with the link; the robots are evicted meanwhile, and
            // start again from their admission.
            self.posed.fill(false);
            self.done_waiting.fill(false);
            self.up.clear();
            self.asked = None;
        }
        Ok(())
    }

    /// While the link is down: introduce this host again now and then (the first hello that
    /// gets through is answered with a welcome), tell its monitors, and give up after the heal
    /// period.
    fn while_away(&mut self) -> Result<(), BridgeError> {
        let Some(since) = self.away else {
            return Ok(());
        };
        if since.elapsed() > self.args.heal {
            return Err(BridgeError::Runtime(format!(
                "the link to the world's host of swarm '{}' stayed down for {:.0} s; this host's agents stop",
                self.args.swarm,
                self.args.heal.as_secs_f64()
            )));
        }
        if self.asked.is_none_or(|at| at.elapsed() >= REHELLO) {
            self.asked = Some(Instant::now());
            self.link
                .send(&mut vec![introduction(self.args, Some(self.session))])?;
            self.ports.status(&StatusMsg {
                state: RunState::LinkDown.code(),
                ticks_per_s: 0.0,
                ..self.status
            });
        }
        Ok(())
    }

    /// Passes on what came down from the world's host.
    fn take(&mut self, d: Down) -> Result<(), BridgeError> {
        match d {
            Down::Tick { snapshot, tick } => {
                if !snapshot.is_empty() {
                    self.ports.snapshot(&snapshot)?;
                    // Far monitors see the robots of the other hosts too.
                    for p in &snapshot {
                        if self.has(p.id) {
                            continue;
                        }
                        let Some(slot) = RobotId::new(p.id).and_then(|id| self.others.get_mut(id))
                        else {
                            continue;
                        };
                        if slot.is_none()
                            && let Some(id) = RobotId::new(p.id)
                        {
                            *slot = Some(self.ports.robot_pose_publisher(id)?);
                        }
                        if let Some(publisher) = slot {
                            publisher.send(p)?;
                        }
                    }
                }
                self.ports.tick(&tick)?;
                if tick.is_stop() {
                    self.ended = Some(Instant::now());
                }
            }
            Down::Admit(a) if self.has(a.id) => self.ports.admit(&a)?,
            Down::Status(s) => {
                self.status = s;
                if self.away.is_none() {
                    self.ports.status(&s);
                }
            }
            Down::Welcome { host, .. } if host == self.args.host => {
                if let Some(since) = self.away.take() {
                    swarm_common::eline!(
                        "swarm-bridge: host '{}': the link to the world's host is back after {:.1} s; its robots ask to join again",
                        self.args.host,
                        since.elapsed().as_secs_f64()
                    );
                    self.ports.status(&self.status);
                }
            }
            Down::Refused { host, reason } if host == self.args.host => {
                return Err(BridgeError::Refused(reason));
            }
            Down::Ended { reason } => {
                return Err(BridgeError::Runtime(format!(
                    "{reason}; this host's agents stop"
                )));
            }
            _ => {}
        }
        Ok(())
    }

    /// Collects the agents' poses, then their `done`s, and the monitors' requests.
    fn hear_agents(&mut self) -> Result<(), BridgeError> {
        let mut dones: Vec<RobotId> = Vec::new();
        self.ports.wait_done(Duration::ZERO, |id| dones.push(id))?;
        // States, then poses: an agent sends its state before its pose and signals only after
        // its pose is out, so every state and pose a `done` stands for is drained here, and
        // goes up ahead of it, in the order the world needs them.
        let (session, first, last, up) = (self.session, self.first, self.last, &mut self.up);
        self.ports.drain_states(|bytes| {
            if RobotCheckpoint::decode(bytes)
                .is_ok_and(|cp| cp.session == session && (first..=last).contains(&cp.id.get()))
            {
                up.push(Up::State(bytes.to_vec()));
            }
        })?;
        self.ports.drain_poses(|p, _| {
            if p.session == session && (first..=last).contains(&p.id) {
                up.push(Up::Pose(*p));
            }
        })?;
        // A `done` goes up only behind a pose of its robot: one seen here ahead of its pose
        // (the agent's publisher was still connecting) would reach the world first, which
        // takes such a `done` back as forged, and the robot would never answer.
        for item in &self.up {
            if let Up::Pose(p) = item
                && let Some(id) = RobotId::new(p.id)
                && let Some(posed) = self.posed.get_mut(id)
            {
                *posed = true;
            }
        }
        for id in dones {
            if self.has(id.get())
                && let Some(waiting) = self.done_waiting.get_mut(id)
            {
                *waiting = true;
            }
        }
        for (id, waiting) in self.done_waiting.iter_mut() {
            if *waiting && self.posed[id] {
                *waiting = false;
                self.posed[id] = false;
                self.up.push(Up::Done(id.get()));
            }
        }
        for c in self.ports.controls() {
            self.up.push(Up::Control(c));
        }
        for item in &self.up {
            if let Up::Pose(p) = item
                && let Some(id) = RobotId::new(p.id)
                && self.pids[id] != p.pid
                && self.ports.agent_pid(id) == Some(p.pid)
            {
                // The kernel says this process holds the robot's name: watch it from now on.
                self.pids[id] = p.pid;
            }
        }
        Ok(())
    }

    /// Reports the agents whose process is gone (after the run's end, they leave as they should).
    fn watch_agents(&mut self) {
        let mut died = false;
        for (id, pid) in self.pids.iter_mut() {
            if *pid == 0 || liveness::process_alive(*pid) {
                continue;
            }
            if self.ended.is_none() {
                swarm_common::eline!(
                    "swarm-bridge: host '{}': robot {id}'s agent (process {pid}) is gone",
                    self.args.host
                );
                self.up.push(Up::Gone(id.get()));
                died = true;
            }
            *pid = 0;
        }
        if died {
            let _ = swarm_ipc::clean::inspect(&self.args.swarm, true);
        }
    }
}
