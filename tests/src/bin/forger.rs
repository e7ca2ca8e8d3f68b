//! A hostile neighbour for the trust tests: a process of the same user that knows a swarm's name
//! and publishes poses in another robot's name on the swarm's pose service, a non-finite one for
//! every tick it sees, plus a join in that robot's name, and a `done` in every robot's name on
//! the world's doorbell as soon as it sees a tick (before the honest robots have answered it). It holds no claim on the
//! robot's name, so the world and the peers must ignore all of it.
//!
//! With `--noise SEED` it also sends, for every tick, poses whose every field is drawn at random
//! (the session right or wrong, ids in and out of the run, steps near the tick or anywhere,
//! non-finite and absurd numbers, any flags) and control requests the world must refuse (another
//! session, or a rate out of range): the wire fuzz of the processes that read those services.
//!
//! With `--flood` it publishes in the robot's name as fast as it can, between ticks too: poses
//! for the step the honest robot is about to send, each followed by a `done` in its name, so
//! that its queue at every reader is always full.
//!
//! `forger SWARM ID SECONDS [--noise SEED | --flood]`

#![allow(clippy::cast_possible_truncation)] // noise: truncating random words is the point

use std::process::ExitCode;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use swarm_common::model::id::RobotId;
use swarm_ipc::doorbell::Doorbell;
use swarm_ipc::wire::Request;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Announcement, ControlMsg, PoseMsg, TickMsg, service_names};

/// xorshift64: the same noise for the same seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }

    /// A number from the values that break arithmetic, or an ordinary one.
    fn number(&mut self) -> f64 {
        const NASTY: [f64; 8] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
            1e300,
            -1e-300,
        ];
        match self.below(3) {
            0 => NASTY[self.below(8) as usize],
            1 => f64::from_bits(self.next()),
            _ => (self.below(2000) as f64 - 1000.0) / 10.0,
        }
    }

    fn pose(&mut self, session: u64, robots: u64, tick: u64) -> PoseMsg {
        PoseMsg {
            session: if self.below(4) == 0 {
                self.next()
            } else {
                session
            },
            step: match self.below(3) {
                0 => self.next(),
                _ => tick + self.below(3),
            },
            id: u32::try_from(self.below(robots + 2)).unwrap_or(0),
            pid: u32::try_from(self.below(1 << 22)).unwrap_or(0),
            behaviour: self.next() as u8,
            flags: self.next() as u8,
            reserved: [0; 6],
            x: self.number(),
            y: self.number(),
            theta: self.number(),
            v: self.number(),
            omega: self.number(),
            nearest: self.number(),
            farthest: self.number(),
            bsrt: [self.next(), self.next(), self.next(), self.next()],
            switches: self.next(),
            // Junk names too: not UTF-8, no terminating zero.
            law: self
                .next()
                .to_le_bytes()
                .repeat(2)
                .try_into()
                .unwrap_or_default(),
        }
    }

    /// A request the world must not act on.
    fn control(&mut self, session: u64) -> ControlMsg {
        let bad_rates = [f64::NAN, -1.0, 1e-300, 1e300, f64::INFINITY];
        if self.below(2) == 0 {
            ControlMsg {
                session: session ^ (1 + self.below(u64::MAX - 1)),
                command: u32::try_from(self.below(6)).unwrap_or(0),
                reserved: 0,
                rate_hz: self.number(),
            }
        } else if self.below(3) == 0 {
            // The right session, a code nobody defined.
            ControlMsg {
                session,
                command: 5 + u32::try_from(self.below(1000)).unwrap_or(0),
                reserved: 0,
                rate_hz: 0.0,
            }
        } else {
            ControlMsg {
                session,
                command: Request::SetRate.code(),
                reserved: 0,
                rate_hz: bad_rates[self.below(5) as usize],
            }
        }
    }
}

/// The forger's ports on the swarm's services.
struct Ports {
    config: iceoryx2::port::subscriber::Subscriber<ipc::Service, [u8], ()>,
    ticks: iceoryx2::port::subscriber::Subscriber<ipc::Service, TickMsg, ()>,
    poses: iceoryx2::port::publisher::Publisher<ipc::Service, PoseMsg, ()>,
    controls: iceoryx2::port::publisher::Publisher<ipc::Service, ControlMsg, ()>,
}

impl Ports {
    /// Opens the services; the poses go on the shard of robot `id`, whose name is forged.
    fn open(node: &Node<ipc::Service>, swarm: &SwarmName, id: u32) -> Option<Self> {
        let name = |s: String| ServiceName::new(&s).expect("a service name");
        let config = node
            .service_builder(&name(service_names::config(swarm)))
            .publish_subscribe::<[u8]>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let ticks = node
            .service_builder(&name(service_names::tick(swarm)))
            .publish_subscribe::<TickMsg>()
            .open()
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let poses = node
            .service_builder(&name(service_names::pose(
                swarm,
                RobotId::new(id).map_or(0, service_names::pose_shard_of),
            )))
            .publish_subscribe::<PoseMsg>()
            .open()
            .ok()?
            .publisher_builder()
            .create()
            .ok()?;
        let controls = node
            .service_builder(&name(service_names::control(swarm)))
            .publish_subscribe::<ControlMsg>()
            .open()
            .ok()?
            .publisher_builder()
            .create()
            .ok()?;
        Some(Self {
            config,
            ticks,
            poses,
            controls,
        })
    }
}

/// What the forger does besides its poses, joins and `done`s at each tick.
struct Mode {
    noise: Option<Rng>,
    flood: bool,
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (Some(swarm), Some(id), Some(secs)) = (
        args.get(1).and_then(|a| a.parse::<SwarmName>().ok()),
        args.get(2).and_then(|a| a.parse::<u32>().ok()),
        args.get(3).and_then(|a| a.parse::<f64>().ok()),
    ) else {
        eprintln!("usage: forger SWARM ID SECONDS [--noise SEED | --flood]");
        return ExitCode::from(2);
    };
    let mode = match (args.get(4).map(String::as_str), args.get(5)) {
        (None, _) => Mode {
            noise: None,
            flood: false,
        },
        (Some("--noise"), Some(seed)) => match seed.parse::<u64>() {
            Ok(seed) => Mode {
                noise: Some(Rng(seed | 1)),
                flood: false,
            },
            Err(_) => return ExitCode::from(2),
        },
        (Some("--flood"), None) => Mode {
            noise: None,
            flood: true,
        },
        _ => return ExitCode::from(2),
    };
    set_log_level(LogLevel::Fatal);
    let forging = Duration::from_secs_f64(secs);
    // A neighbour that knows the swarm's name knows its file prefix too.
    let (config, entered) = swarm_ipc::domain::enter(&swarm).expect("a configuration");
    let builder = NodeBuilder::new()
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled);
    let node = swarm_ipc::node::create_node(&builder).expect("a node");
    drop(entered);
    let sent = forge(&node, &swarm, id, mode, forging);
    drop(node);
    // A process of the swarm's files, not of the project: it removes what iceoryx2 leaves of
    // the swarm when it is the last one out, as every swarm process does.
    let _ = swarm_ipc::clean::inspect(&swarm, true);
    match sent {
        Some(sent) => {
            println!("{sent}");
            ExitCode::SUCCESS
        }
        None => ExitCode::from(1),
    }
}

/// How long the forger waits for a world to announce its run: the SECONDS it forges count from
/// the announcement, since a loaded machine took longer than they last to start the world.
const WAIT_FOR_WORLD: Duration = Duration::from_secs(120);

/// Forges in robot `id`'s name until the run stops or `forging` has passed since the run was
/// announced; how many messages it sent, or `None` if no world announced a run in time.
fn forge(
    node: &Node<ipc::Service>,
    swarm: &SwarmName,
    id: u32,
    mut mode: Mode,
    forging: Duration,
) -> Option<u64> {
    let deadline = Instant::now() + WAIT_FOR_WORLD;
    // Wait for the world's announcement: it names the session to forge.
    let Ports {
        config,
        ticks,
        poses,
        controls,
    } = loop {
        if let Some(p) = Ports::open(node, swarm, id) {
            break p;
        }
        if Instant::now() > deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let (session, robots) = loop {
        if let Ok(Some(s)) = config.receive()
            && let Ok(a) = Announcement::from_bytes(s.payload())
        {
            break (a.session, a.config.robots.len());
        }
        if Instant::now() > deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let deadline = Instant::now() + forging;
    // The world hands its doorbell to anyone who connects to its name, as it does to agents.
    let (_, bell) = Doorbell::of_world(swarm).ok()?;
    // A test starts the run's agents once it reads this.
    eprintln!("forger: forging in robot {id}'s name on session {session}");
    let forged = |step: u64, flags: u8| PoseMsg {
        session,
        step,
        id,
        pid: std::process::id(),
        flags,
        x: f64::NAN,
        ..PoseMsg::default()
    };
    let _ = poses.send_copy(forged(0, flags::JOIN));
    let mut sent = 0u64;
    let mut tick = 0;
    let robot = RobotId::new(id);
    let mut running = true;
    while running && Instant::now() < deadline {
        if mode.flood {
            // A valid-looking pose for the step the honest robot sends next, from the wrong
            // publisher, and its `done`, without pause.
            for _ in 0..64 {
                let mut p = forged(tick + 1, 0);
                p.x = 0.5;
                let _ = poses.send_copy(p);
                if let Some(r) = robot {
                    bell.signal(r, true);
                }
                sent += 1;
            }
        }
        while let Ok(Some(t)) = ticks.receive() {
            if t.session != session {
                continue;
            }
            tick = t.tick;
            // The run is over: so is the forgery.
            running &= !t.is_stop();
            let _ = poses.send_copy(forged(t.tick + 1, 0));
            let _ = poses.send_copy(forged(t.tick + 1, flags::PEER_FAULT));
            // Every robot's `done` at once, and a ring that wakes the agents for nothing.
            for r in 1..=robots {
                if let Some(r) = u32::try_from(r).ok().and_then(RobotId::new) {
                    bell.signal(r, true);
                }
            }
            bell.ring();
            sent += 2;
            if let Some(rng) = &mut mode.noise {
                for _ in 0..8 {
                    let _ = poses.send_copy(rng.pose(session, robots as u64, t.tick));
                }
                let _ = controls.send_copy(rng.control(session));
                sent += 9;
            }
        }
        if !mode.flood {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
    Some(sent)
}
