//! The bridge on the world's host. It speaks for the far robots: it holds their names, passes
//! each tick (after its snapshot) and each admission down, and publishes what comes up (poses,
//! then `done`s) as their agents would. A far agent that dies, or a far host that is lost, is
//! answered for with a `GONE` report, so the world evicts it within the tick, and the run goes
//! on.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::run::resume::RobotCheckpoint;
use swarm_ipc::claim::{Claim, Refused};
use swarm_ipc::proxy::ProxyPorts;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Command, PoseMsg, TickMsg};

use crate::hop::{Down, PROTOCOL, Up};
use crate::link::{Link, Side};
use crate::{BridgeError, HomeArgs};

/// How long the bridge waits on the network before it looks at the world's services again: the
/// delay a tick can take to leave this host (the bridge polls, at the cost of some CPU).
const POLL: Duration = Duration::from_micros(50);

/// How long, after the run's last tick, the far hosts have to finish before this bridge leaves.
const LINGER: Duration = Duration::from_secs(3);

/// A far host and the robots it runs.
struct FarHost {
    first: u32,
    last: u32,
    present: bool,
    _claims: Vec<Claim>,
}

/// Why a far robot is answered for by the bridge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Gone {
    /// Its agent died on its host.
    Agent,
    /// Its host is lost.
    Host,
}

/// A far bridge's introduction, as far as the checks need it.
struct Hello<'a> {
    host: &'a str,
    protocol: u32,
    robots: (u32, u32),
    session: Option<u64>,
}

/// What a hello that passes the checks is.
#[derive(Debug, PartialEq, Eq)]
enum Admit {
    /// A host not seen before.
    New,
    /// A host seen before, back with the same robots.
    Again,
}

/// The checks a far bridge's hello must pass, against the run (`session`, `robots`) and the
/// hosts already known (name, robots): the same protocol, the same session if it served one,
/// robots of the run, none carried by another host. One line says why not.
fn check_hello(
    h: &Hello<'_>,
    (run_session, robots): (u64, usize),
    known: &[(&str, (u32, u32))],
) -> Result<Admit, String> {
    let (first, last) = h.robots;
    if h.protocol != PROTOCOL {
        return Err(format!(
            "bridge protocol {}, but the world's host speaks {PROTOCOL}: use the same release on every host",
            h.protocol
        ));
    }
    if let Some(s) = h.session.filter(|&s| s != run_session) {
        return Err(format!(
            "it served session {s}, but the world now runs session {run_session}: restart its agents and its bridge"
        ));
    }
    if first == 0 || first > last || last as usize > robots {
        return Err(format!(
            "robots {first}-{last} are not robots of this run (1-{robots})"
        ));
    }
    if let Some((_, had)) = known.iter().find(|(name, _)| *name == h.host) {
        // The same host again (a bridge that came back): it must bring the same robots.
        return if *had == h.robots {
            Ok(Admit::Again)
        } else {
            Err(format!(
                "host '{}' ran robots {}-{} and now names {first}-{last}",
                h.host, had.0, had.1
            ))
        };
    }
    if let Some((other, (a, b))) = known.iter().find(|(_, (a, b))| first <= *b && *a <= last) {
        return Err(format!(
            "robots {}-{} are already bridged from host '{other}'",
            first.max(*a),
            last.min(*b)
        ));
    }
    Ok(Admit::New)
}

struct Home {
    swarm: SwarmName,
    ports: ProxyPorts,
    link: Link,
    hosts: HashMap<String, FarHost>,
    owner: IdVec<Option<String>>,
    gone: IdVec<Option<Gone>>,
    /// Far robots answered for in the tick under way.
    answered: IdVec<bool>,
    tick: Option<TickMsg>,
    down: Vec<Down>,
    /// Messages dropped because their host was not welcomed or does not run the robot.
    dropped: u64,
}

/// Dropped messages are printed, but no more than this many: a rogue peer that publishes in a
/// loop must not fill the log.
const DROPS_SHOWN: u64 = 5;

/// Runs the world-host bridge until the world's run ends, it is stopped, or the world dies.
pub fn run(args: &HomeArgs) -> Result<(), BridgeError> {
    // Listen first: far bridges may start before the world, and their hellos wait in the
    // inbox until the world has announced its run.
    let link = Link::open(
        &Side::Listen(args.listen.clone()),
        &args.swarm,
        "world",
        args.wait,
    )?
    .with_key(args.key.clone());
    let ports = match ProxyPorts::attach(&args.swarm, args.wait) {
        Ok(p) => p,
        Err(e) => {
            link.close();
            return Err(e.into());
        }
    };
    let n = ports.announcement().config.robots.len();
    swarm_common::eline!(
        "swarm-bridge: swarm '{}' ({n} robots, world process {}) open to far hosts on {}",
        args.swarm,
        ports.announcement().world_pid,
        args.listen
    );
    let mut home = Home {
        swarm: args.swarm.clone(),
        ports,
        link,
        hosts: HashMap::new(),
        owner: IdVec::filled(n, None),
        gone: IdVec::filled(n, None),
        answered: IdVec::filled(n, false),
        tick: None,
        down: Vec::new(),
        dropped: 0,
    };
    let result = home.serve();
    home.link.close();
    if home.dropped > 0 {
        swarm_common::eline!(
            "swarm-bridge: dropped {} messages from hosts that were not welcomed or do not run the robot named",
            home.dropped
        );
    }
    result
}

impl Home {
    fn serve(&mut self) -> Result<(), BridgeError> {
        let mut world_checked = Instant::now();
        let mut ended: Option<Instant> = None;
        loop {
            if self.ports.stop_requested() {
                self.end(format!(
                    "the world's host bridge of swarm '{}' was stopped",
                    self.swarm
                ));
                return Ok(());
            }
            if let Some(at) = ended {
                // The run is over: leave once every far host has gone (or a while passed).
                self.follow_presence();
                if self.hosts.values().all(|h| !h.present) || at.elapsed() > LINGER {
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
            if let Some(t) = self.ports.latest_tick()? {
                let snapshot = self.ports.latest_snapshot()?.unwrap_or_default();
                self.down.push(Down::Tick {
                    snapshot,
                    tick: Box::new(t),
                });
                self.link.send(&mut self.down)?;
                self.tick = Some(t);
                self.answered.fill(false);
                if t.is_stop() {
                    ended = Some(Instant::now());
                    continue;
                }
                self.answer_for_gone()?;
            }
            for a in self.ports.admissions()? {
                if self.owner.get_raw(a.id).is_some_and(Option::is_some) {
                    self.down.push(Down::Admit(Box::new(a)));
                }
            }
            if let Some(s) = self.ports.latest_status() {
                self.down.push(Down::Status(s));
            }
            self.link.send(&mut self.down)?;
            // The one wait of the loop: on the network, which wakes within microseconds.
            let mut wait = POLL;
            while let Some((host, batch)) = self.link.recv::<Up>(wait)? {
                for up in batch {
                    self.take(&host, up)?;
                }
                wait = Duration::ZERO;
            }
            self.link.send(&mut self.down)?;
            self.follow_presence();
            self.answer_for_gone()?;
            if world_checked.elapsed() > Duration::from_millis(200) {
                if !self.ports.world_alive() {
                    self.end(format!("the world of swarm '{}' is gone", self.swarm));
                    return Err(BridgeError::Runtime(format!(
                        "the world of swarm '{}' (process {}) is gone",
                        self.swarm,
                        self.ports.announcement().world_pid
                    )));
                }
                world_checked = Instant::now();
            }
        }
    }

    /// Tells the far hosts the run is over for them, and why, so that they leave rather than
    /// wait for the link to come back.
    fn end(&mut self, reason: String) {
        self.down.push(Down::Ended { reason });
        if let Err(e) = self.link.send(&mut self.down) {
            swarm_common::eline!("swarm-bridge: could not tell the far hosts the run is over: {e}");
        }
    }

    /// Whether `id` is one of `host`'s robots.
    fn owned_by(&self, id: RobotId, host: &str) -> bool {
        self.owner
            .get(id)
            .is_some_and(|o| o.as_deref() == Some(host))
    }

    fn take(&mut self, host: &str, up: Up) -> Result<(), BridgeError> {
        match up {
            Up::Hello {
                protocol,
                host: named,
                first,
                last,
                session,
            } => {
                let reply = if named == host {
                    self.welcome(host, protocol, (first, last), session)
                } else {
                    Err(format!(
                        "a bridge publishing as '{host}' calls itself '{named}'"
                    ))
                };
                self.down.push(match reply {
                    Ok(()) => Down::Welcome {
                        host: host.to_owned(),
                        announcement: self.ports.announcement().to_bytes(),
                        resume: self.ports.resume_table().map(<[u8]>::to_vec),
                    },
                    Err(reason) => {
                        swarm_common::eline!("swarm-bridge: refused host '{host}': {reason}");
                        Down::Refused {
                            host: host.to_owned(),
                            reason,
                        }
                    }
                });
                // The tick under way again, behind the welcome: a host back after a cut missed
                // the ticks in between, and its agents learn from this one where they stand
                // (evicted meanwhile, they ask to join).
                if matches!(self.down.last(), Some(Down::Welcome { .. }))
                    && let Some(t) = self.tick
                {
                    let snapshot = self.ports.latest_snapshot()?.unwrap_or_default();
                    self.down.push(Down::Tick {
                        snapshot,
                        tick: Box::new(t),
                    });
                }
            }
            Up::Pose(p) => {
                let Some(id) = RobotId::new(p.id).filter(|&id| self.owned_by(id, host)) else {
                    self.drop_from(host, "a pose");
                    return Ok(());
                };
                if p.flags & flags::JOIN != 0 {
                    // A restarted agent: it answers for itself again once admitted.
                    self.gone[id] = None;
                }
                self.ports.publish_pose(&p)?;
            }
            Up::Done(raw) => {
                if let Some(id) = RobotId::new(raw).filter(|&id| self.owned_by(id, host)) {
                    // Only the first `done` of a roster robot in this tick answers it (a
                    // restarted agent's join or admission sends one too).
                    let answer =
                        self.tick.is_some_and(|t| t.roster.contains(id)) && !self.answered[id];
                    self.answered[id] = true;
                    self.ports.signal_done(id, answer);
                } else {
                    self.drop_from(host, "a done");
                }
            }
            Up::State(bytes) => {
                match RobotCheckpoint::decode(&bytes)
                    .ok()
                    .map(|cp| cp.id)
                    .filter(|&id| self.owned_by(id, host))
                {
                    Some(id) => self.ports.publish_state(id, &bytes)?,
                    None => self.drop_from(host, "a state"),
                }
            }
            Up::Gone(raw) => {
                if let Some(id) = RobotId::new(raw).filter(|&id| self.owned_by(id, host)) {
                    self.gone[id] = Some(Gone::Agent);
                } else {
                    self.drop_from(host, "a death report");
                }
            }
            // A far monitor's request speaks for the world's run: only a host that was
            // welcomed (and is still here) may make it.
            Up::Control(c) if self.hosts.get(host).is_some_and(|h| h.present) => {
                self.ports.control(&c)?;
            }
            Up::Control(_) => self.drop_from(host, "a control request"),
        }
        Ok(())
    }

    /// Counts a message of `host`'s that is not acted on, and says so the first few times.
    fn drop_from(&mut self, host: &str, what: &str) {
        self.dropped += 1;
        if self.dropped <= DROPS_SHOWN {
            swarm_common::eline!(
                "swarm-bridge: dropped {what} from '{host}': not a welcomed host, or not its robot{}",
                if self.dropped == DROPS_SHOWN {
                    " (further drops are counted, not shown)"
                } else {
                    ""
                }
            );
        }
    }

    /// Takes `host` in with its robots `first..=last`, or says why not.
    fn welcome(
        &mut self,
        host: &str,
        protocol: u32,
        (first, last): (u32, u32),
        session: Option<u64>,
    ) -> Result<(), String> {
        let a = self.ports.announcement();
        let known: Vec<(&str, (u32, u32))> = self
            .hosts
            .iter()
            .map(|(h, f)| (h.as_str(), (f.first, f.last)))
            .collect();
        match check_hello(
            &Hello {
                host,
                protocol,
                robots: (first, last),
                session,
            },
            (a.session, a.config.robots.len()),
            &known,
        )? {
            Admit::Again => {
                self.present(host, true);
                return Ok(());
            }
            Admit::New => {}
        }
        let n = a.config.robots.len();
        let mut claims = Vec::new();
        for raw in first..=last {
            let id = RobotId::new(raw).ok_or("robot 0 does not exist")?;
            claims.push(self.ports.claim(id).map_err(|r| match r {
                Refused::Held(pid) => {
                    format!("robot {raw} already has an agent (process {pid}) on the world's host")
                }
                Refused::Failed(why) => format!("robot {raw} cannot be claimed: {why}"),
            })?);
        }
        for id in RobotId::all(n).filter(|id| (first..=last).contains(&id.get())) {
            self.owner[id] = Some(host.to_owned());
            self.gone[id] = None;
        }
        self.hosts.insert(
            host.to_owned(),
            FarHost {
                first,
                last,
                present: true,
                _claims: claims,
            },
        );
        swarm_common::eline!("swarm-bridge: host '{host}' joined with robots {first}-{last}");
        Ok(())
    }

    fn present(&mut self, host: &str, present: bool) {
        let Some(h) = self.hosts.get_mut(host) else {
            return;
        };
        if h.present == present {
            return;
        }
        h.present = present;
        let (first, last) = (h.first, h.last);
        if present {
            swarm_common::eline!("swarm-bridge: host '{host}' is back (robots {first}-{last})");
        } else {
            swarm_common::eline!(
                "swarm-bridge: host '{host}' is lost (robots {first}-{last}): its robots leave the swarm"
            );
            for raw in first..=last {
                if let Some(g) = RobotId::new(raw).and_then(|id| self.gone.get_mut(id)) {
                    *g = Some(Gone::Host);
                }
            }
        }
    }

    fn follow_presence(&mut self) {
        for (host, present) in self.link.presence() {
            self.present(&host, present);
        }
    }

    /// Answers the tick under way for every far robot that cannot: a `GONE` report and a
    /// `done`, which the world takes as the robot's death.
    fn answer_for_gone(&mut self) -> Result<(), BridgeError> {
        let Some(t) = self.tick.filter(|t| t.order() == Ok(Command::Step)) else {
            return Ok(());
        };
        let session = self.ports.announcement().session;
        for (id, why) in self.gone.iter() {
            let Some(why) = *why else { continue };
            if !t.roster.contains(id) || self.answered[id] {
                continue;
            }
            let host = self.owner[id].clone().unwrap_or_default();
            let report = PoseMsg::gone(
                id.get(),
                t.tick + 1,
                (session, std::process::id()),
                &host,
                why == Gone::Host,
            );
            self.ports.publish_pose(&report)?;
            self.ports.signal_done(id, true);
            self.answered[id] = true;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hello(host: &str, protocol: u32, robots: (u32, u32), session: Option<u64>) -> Hello<'_> {
        Hello {
            host,
            protocol,
            robots,
            session,
        }
    }

    #[test]
    fn a_hello_is_checked_against_the_protocol_the_session_the_run_and_the_other_hosts() {
        let run = (77, 8);
        let known = [("b", (5, 6))];
        assert_eq!(
            check_hello(&hello("c", PROTOCOL, (7, 8), None), run, &known),
            Ok(Admit::New)
        );
        assert_eq!(
            check_hello(&hello("b", PROTOCOL, (5, 6), Some(77)), run, &known),
            Ok(Admit::Again)
        );
        let refused = |h: Hello<'_>, needle: &str| {
            let why = check_hello(&h, run, &known).unwrap_err();
            assert!(why.contains(needle), "{why}");
            assert_eq!(why.lines().count(), 1);
        };
        refused(hello("c", PROTOCOL + 1, (7, 8), None), "bridge protocol");
        refused(hello("c", PROTOCOL, (7, 8), Some(76)), "session 76");
        refused(hello("c", PROTOCOL, (7, 9), None), "not robots of this run");
        refused(
            hello("c", PROTOCOL, (6, 7), None),
            "already bridged from host 'b'",
        );
        refused(hello("b", PROTOCOL, (5, 7), None), "ran robots 5-6");
    }
}
