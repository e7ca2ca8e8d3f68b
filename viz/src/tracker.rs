//! What the server knows of a swarm: the monitor's state (announcement, status, roster, each
//! robot's latest pose), the whole ticks it has every roster robot's pose of, and the events
//! it saw happen. A tick whose poses were lost (a viewer that fell behind, a subscriber that
//! overflowed) is skipped, never drawn half.

use std::collections::BTreeMap;

use swarm_common::model::id::RobotId;
use swarm_common::run::event::EventKind;
use swarm_ipc::monitor::MonitorSink;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Announcement, EventMsg, PoseMsg, StatusMsg, TickMsg};
use swarm_monitor::app::{App, WorldState};
use swarm_monitor::source::View;

/// Ticks whose poses are waited for at once: poses of one tick arrive within microseconds of
/// each other, so a tick still short after this many newer ones has lost a pose.
const PENDING: usize = 8;

/// How bad an event is, as Foxglove's log levels say it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// News.
    Info,
    /// A robot or host lost.
    Warning,
}

/// Something that happened to the swarm.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Event {
    /// The tick it was seen at.
    pub tick: u64,
    /// Its kind: the world's (`joined`, `died`, `hung`, `evicted`, `rejoined`, `quarantined`),
    /// or, where the world's events do not come (a far host, a replay), what the ticks show
    /// (`joined`, `left`, `rejoined`), `host-lost`, `run`.
    pub kind: &'static str,
    /// What happened.
    pub message: String,
    /// How bad.
    pub level: Level,
}

/// A tick with the pose of every robot in its roster, by id.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// The step the poses are at.
    pub step: u64,
    /// The poses.
    pub poses: Vec<PoseMsg>,
}

/// The server's state of one swarm name, across worlds.
pub struct Tracker {
    /// The monitor's state of the attached world.
    pub app: App,
    /// Poses of ticks not yet whole, by step.
    pending: BTreeMap<u64, BTreeMap<u32, PoseMsg>>,
    /// Roster sizes by tick: the poses of step `k + 1` come from tick `k`'s roster.
    rosters: BTreeMap<u64, usize>,
    /// Whole ticks not yet taken, oldest first.
    ready: Vec<Tick>,
    /// The newest whole tick.
    last_step: Option<u64>,
    events: Vec<Event>,
    seen: Vec<bool>,
    last_state: WorldState,
    /// The world's own events came in this run: what the ticks show is not told again.
    world_events: bool,
}

impl Tracker {
    /// A tracker of `swarm` that has seen nothing.
    pub fn new(swarm: &SwarmName) -> Self {
        Self {
            app: App::new(swarm),
            pending: BTreeMap::new(),
            rosters: BTreeMap::new(),
            ready: Vec::new(),
            last_step: None,
            events: Vec::new(),
            seen: Vec::new(),
            last_state: WorldState::NoWorld,
            world_events: false,
        }
    }

    /// The whole ticks completed since the last call, oldest first.
    pub fn take_ticks(&mut self) -> Vec<Tick> {
        self.complete();
        std::mem::take(&mut self.ready)
    }

    /// The events since the last call.
    pub fn take_events(&mut self) -> Vec<Event> {
        if self.app.state != self.last_state {
            self.last_state = self.app.state;
            let tick = self.app.status.map_or(0, |s| s.tick);
            self.events.push(Event {
                tick,
                kind: "run",
                message: format!("world {}", self.app.state.label()),
                level: if self.app.state == WorldState::Gone {
                    Level::Warning
                } else {
                    Level::Info
                },
            });
        }
        std::mem::take(&mut self.events)
    }

    fn expected(&self, step: u64) -> usize {
        step.checked_sub(1)
            .and_then(|t| self.rosters.get(&t).copied())
            .or_else(|| self.app.roster.map(|r| r.len()))
            .unwrap_or(self.app.robots.len())
    }

    fn complete(&mut self) {
        let whole: Vec<u64> = self
            .pending
            .iter()
            .filter(|(step, poses)| poses.len() >= self.expected(**step) && !poses.is_empty())
            .map(|(&step, _)| step)
            .collect();
        for step in whole {
            let Some(poses) = self.pending.remove(&step) else {
                continue;
            };
            if self.last_step.is_some_and(|l| step <= l) {
                continue;
            }
            self.last_step = Some(step);
            self.ready.push(Tick {
                step,
                poses: poses.into_values().collect(),
            });
        }
        // Older ticks than a whole one will not be drawn.
        if let Some(l) = self.last_step {
            self.pending.retain(|&s, _| s > l);
            self.rosters.retain(|&t, _| t + 1 > l);
        }
        while self.pending.len() > PENDING {
            self.pending.pop_first();
        }
        while self.rosters.len() > PENDING * 4 {
            self.rosters.pop_first();
        }
    }
}

impl MonitorSink for Tracker {
    fn announcement(&mut self, a: Announcement) {
        let n = a.config.robots.len();
        self.events.push(Event {
            tick: 0,
            kind: "run",
            message: format!(
                "run announced: {n} robots, session {:016x}{}",
                a.session,
                if a.replay { " (a replay)" } else { "" }
            ),
            level: Level::Info,
        });
        self.app.attach(a);
        self.pending.clear();
        self.rosters.clear();
        self.ready.clear();
        self.last_step = None;
        self.seen = vec![false; n];
        self.world_events = false;
    }

    fn status(&mut self, s: &StatusMsg) {
        self.app.ingest_status(s);
    }

    fn pose(&mut self, p: &PoseMsg) {
        let Some(a) = &self.app.announcement else {
            return;
        };
        if p.session != a.session {
            return;
        }
        if p.flags & flags::GONE != 0 {
            let host = p.flags & flags::HOST_LOST != 0;
            self.events.push(Event {
                tick: p.step,
                kind: if host { "host-lost" } else { "left" },
                message: if host {
                    format!("robot {}: its host was lost", p.id)
                } else {
                    format!("robot {}: its agent died on its host", p.id)
                },
                level: Level::Warning,
            });
            return;
        }
        if p.flags & flags::PEER_FAULT != 0 {
            return;
        }
        if let Some(seen) = RobotId::new(p.id).and_then(|id| self.seen.get_mut(id.index()))
            && !*seen
            && !self.world_events
        {
            *seen = true;
            self.events.push(Event {
                tick: p.step,
                kind: "joined",
                message: format!("robot {} joined (pid {})", p.id, p.pid),
                level: Level::Info,
            });
        }
        self.app.ingest_pose(p);
        if self.last_step.is_none_or(|l| p.step > l) && RobotId::new(p.id).is_some() {
            self.pending.entry(p.step).or_default().insert(p.id, *p);
        }
    }

    fn event(&mut self, e: &EventMsg) {
        self.world_event(e);
    }

    fn tick(&mut self, t: &TickMsg) {
        if self
            .app
            .announcement
            .as_ref()
            .is_none_or(|a| a.session != t.session)
        {
            return;
        }
        let before = self.app.roster;
        self.app.ingest_tick(t);
        self.rosters.insert(t.tick, t.roster.len());
        for id in RobotId::all(self.app.robots.len()) {
            let (was, is) = (before.is_none_or(|r| r.contains(id)), t.roster.contains(id));
            if was == is || (before.is_none() && !is) || self.world_events {
                continue;
            }
            self.events.push(if is {
                Event {
                    tick: t.tick,
                    kind: "rejoined",
                    message: format!("robot {id} rejoined the roster"),
                    level: Level::Info,
                }
            } else {
                Event {
                    tick: t.tick,
                    kind: "left",
                    message: format!(
                        "robot {id} left the roster (died, hung or was evicted; the world's log says which)"
                    ),
                    level: Level::Warning,
                }
            });
        }
    }
}

impl Tracker {
    fn world_event(&mut self, e: &EventMsg) {
        let Some(a) = &self.app.announcement else {
            return;
        };
        let (Ok(kind), Some(detail)) = (e.event_kind(), e.detail()) else {
            return;
        };
        if e.session != a.session {
            return;
        }
        self.world_events = true;
        self.app.ingest_event(e);
        self.events.push(Event {
            tick: e.tick,
            kind: kind.name(),
            message: format!("robot {} {}: {detail}", e.id, kind.name()),
            level: match kind {
                EventKind::Joined | EventKind::Rejoined => Level::Info,
                EventKind::Died | EventKind::Hung | EventKind::Evicted | EventKind::Quarantined => {
                    Level::Warning
                }
            },
        });
    }
}

impl View for Tracker {
    fn is_finished(&self) -> bool {
        self.app.state == WorldState::Finished
    }

    fn world_gone(&mut self) {
        self.app.state = WorldState::Gone;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::run::preset;
    use swarm_ipc::wire::{Roster, Topology};

    fn attached(robots: usize) -> Tracker {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.set_robot_count(robots).unwrap();
        let mut t = Tracker::new(&"t".parse().unwrap());
        t.announcement(Announcement {
            session: 9,
            world_pid: 1,
            topology: Topology::Relay,
            bounded: true,
            replay: false,
            config: cfg,
            resume: None,
            checkpoint_every: 0,
        });
        t
    }

    fn pose(id: u32, step: u64) -> PoseMsg {
        PoseMsg {
            session: 9,
            step,
            id,
            x: f64::from(id),
            y: step as f64,
            ..PoseMsg::default()
        }
    }

    fn tick(t: &mut Tracker, k: u64, roster: &Roster) {
        t.tick(&TickMsg {
            session: 9,
            tick: k,
            command: 0,
            robots: 3,
            roster: *roster,
        });
    }

    #[test]
    fn a_tick_is_whole_once_every_roster_robot_s_pose_came() {
        let mut t = attached(3);
        tick(&mut t, 0, &Roster::full(3));
        t.pose(&pose(1, 1));
        t.pose(&pose(3, 1));
        assert!(t.take_ticks().is_empty(), "robot 2's pose is missing");
        t.pose(&pose(2, 1));
        let ticks = t.take_ticks();
        assert_eq!(ticks.len(), 1);
        assert_eq!(ticks[0].step, 1);
        assert_eq!(
            ticks[0].poses.iter().map(|p| p.id).collect::<Vec<_>>(),
            [1, 2, 3]
        );
        // A pose of another session, or of a tick already drawn, changes nothing.
        t.pose(&PoseMsg {
            session: 8,
            ..pose(1, 2)
        });
        t.pose(&pose(1, 1));
        assert!(t.take_ticks().is_empty());
    }

    #[test]
    fn a_tick_that_lost_a_pose_is_skipped_for_a_whole_later_one() {
        let mut t = attached(2);
        tick(&mut t, 0, &Roster::full(2));
        tick(&mut t, 1, &Roster::full(2));
        t.pose(&pose(1, 1));
        t.pose(&pose(1, 2));
        t.pose(&pose(2, 2));
        let ticks = t.take_ticks();
        assert_eq!(ticks.iter().map(|k| k.step).collect::<Vec<_>>(), [2]);
        // Robot 2's late pose of step 1 is too old to draw now.
        t.pose(&pose(2, 1));
        assert!(t.take_ticks().is_empty());
    }

    #[test]
    fn a_robot_that_leaves_the_roster_is_not_waited_for_and_is_an_event() {
        let mut t = attached(2);
        tick(&mut t, 0, &Roster::full(2));
        let mut one = Roster::default();
        one.insert(RobotId::FIRST);
        tick(&mut t, 1, &one);
        t.pose(&pose(1, 2));
        assert_eq!(t.take_ticks().len(), 1, "step 2 needs robot 1 alone");
        let events = t.take_events();
        assert!(
            events
                .iter()
                .any(|e| e.kind == "left" && e.message.contains("robot 2")),
            "{events:?}"
        );
        tick(&mut t, 2, &Roster::full(2));
        assert!(t.take_events().iter().any(|e| e.kind == "rejoined"));
    }
}
