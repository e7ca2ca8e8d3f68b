//! Faults the world survives: a robot that died, hung past the tick deadline, or sent data that
//! cannot be true. Each is evicted from the roster at once, so from the next tick on nobody
//! counts it as a peer and its data never enters another robot's decision; each is recorded as
//! an event with how it was detected.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use swarm_common::event::{Event, EventKind};
use swarm_common::id::RobotId;
use swarm_ipc::liveness::process_alive;
use swarm_ipc::wire::{PoseMsg, Roster};

use super::cleaner::Cleaner;
use super::members::Members;
use super::pidwatch::PidWatch;

/// How often the world checks that the robots it waits for still live.
pub(super) const LIVENESS_POLL: Duration = Duration::from_millis(2);

/// A coordinate beyond this is not a robot on a plane (metres, radians).
const ABSURD: f64 = 1e9;

/// Milliseconds since the Unix epoch, to line detections up with faults injected elsewhere.
pub(super) fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

/// Why a pose cannot be taken, if it cannot.
pub(super) fn implausible(p: &PoseMsg, previous: &PoseMsg) -> Option<String> {
    if !p.is_finite() {
        return Some(format!("non-finite pose ({}, {}, {})", p.x, p.y, p.theta));
    }
    if [p.x, p.y, p.theta, p.v, p.omega]
        .iter()
        .any(|v| v.abs() > ABSURD)
    {
        return Some(format!("absurd pose ({:e}, {:e}, {:e})", p.x, p.y, p.theta));
    }
    let jump = (p.x - previous.x).hypot(p.y - previous.y);
    if previous.id != 0 && jump > ABSURD / 1e3 {
        return Some(format!("jumped {jump:e} m in one step"));
    }
    None
}

/// How the world watches its robots and takes out the ones that fail.
pub(super) struct Faults {
    swarm: String,
    pidfds: PidWatch,
    cleaner: Cleaner,
    /// What happened to robots, in order.
    pub(super) events: Vec<Event>,
}

impl Faults {
    pub(super) fn new(swarm: &str, robots: usize) -> Self {
        Self {
            swarm: swarm.to_owned(),
            pidfds: PidWatch::new(robots),
            cleaner: Cleaner::new(swarm),
            events: Vec::new(),
        }
    }

    /// Notes an event.
    pub(super) fn log(&mut self, tick: u64, id: RobotId, kind: EventKind, detail: String) {
        self.events.push(Event {
            tick,
            id,
            kind,
            detail,
        });
    }

    /// Watches robot `id`'s agent from now on.
    pub(super) fn watch(&mut self, id: RobotId, pid: u32) {
        self.pidfds.watch(id, pid);
    }

    /// Whether every roster robot's process has a descriptor.
    pub(super) fn all_watched(&self, roster: &Roster) -> bool {
        self.pidfds.complete(roster)
    }

    /// Sleeps up to `timeout`, waking if a watched agent dies; true if one did.
    pub(super) fn sleep(&self, timeout: Duration) -> bool {
        self.pidfds.sleep(timeout)
    }

    /// Takes robot `id` out of the roster for `kind` (`died`, `hung`, `quarantined`).
    pub(super) fn evict(
        &mut self,
        members: &mut Members,
        tick: u64,
        id: RobotId,
        kind: EventKind,
        detail: String,
    ) {
        if !members.roster.contains(id) {
            return;
        }
        members.roster.remove(id);
        self.pidfds.forget(id);
        eprintln!(
            "swarm-world: '{}' tick {tick}: robot {id} {kind} ({detail}); evicted",
            self.swarm
        );
        self.log(tick, id, kind, detail);
        self.log(
            tick,
            id,
            EventKind::Evicted,
            format!("{kind}; out of the roster from tick {}", tick + 1),
        );
        if kind == EventKind::Died {
            self.cleaner.request();
        }
    }

    /// Evicts every roster robot (that has not signalled this tick, if `only_silent`) whose
    /// process is gone; returns how many.
    pub(super) fn evict_dead(
        &mut self,
        members: &mut Members,
        tick: u64,
        tick_start: Instant,
        only_silent: bool,
    ) -> usize {
        let dead: Vec<RobotId> = members
            .roster
            .ids()
            .filter(|&id| !only_silent || !members.signalled(id))
            .filter(|&id| !process_alive(members.pids[id]))
            .collect();
        for &id in &dead {
            let detail = format!(
                "process {} gone; noticed {:.1} ms into the tick, liveness polled every {} ms; unix_ms={:.1}",
                members.pids[id],
                tick_start.elapsed().as_secs_f64() * 1e3,
                LIVENESS_POLL.as_millis(),
                unix_ms()
            );
            self.evict(members, tick, id, EventKind::Died, detail);
        }
        dead.len()
    }

    /// At the tick deadline: robots still silent are dead or hung.
    pub(super) fn evict_late(
        &mut self,
        members: &mut Members,
        tick: u64,
        tick_start: Instant,
        budget: Duration,
    ) {
        self.evict_dead(members, tick, tick_start, true);
        let hung: Vec<RobotId> = members.silent().collect();
        for id in hung {
            let detail = format!(
                "process {} alive but silent for {} ms (the tick deadline); unix_ms={:.1}",
                members.pids[id],
                budget.as_millis(),
                unix_ms()
            );
            self.evict(members, tick, id, EventKind::Hung, detail);
        }
    }
}
