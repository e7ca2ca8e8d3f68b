//! Faults the world survives: a robot that died, hung past the tick deadline, or sent data that
//! cannot be true. Each is evicted from the roster at once, so from the next tick on nobody
//! counts it as a peer and its data never enters another robot's decision; each is recorded as
//! an event with how it was detected.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::Lockstep;
use crate::summary::Event;

/// How often the world checks that the robots it waits for still live.
pub(super) const LIVENESS_POLL: Duration = Duration::from_millis(2);

/// A process descriptor per robot (Linux `pidfd`): it becomes readable the moment the process
/// exits, so the world can sleep between ticks and still hear a death at once, without reading
/// `/proc` in a loop (which costs CPU in an idle swarm).
pub(super) struct PidWatch {
    fds: Vec<Option<std::os::fd::OwnedFd>>,
}

impl PidWatch {
    pub(super) fn new(robots: usize) -> Self {
        Self {
            fds: (0..=robots).map(|_| None).collect(),
        }
    }

    /// Watches robot `id`'s process (if the kernel has pidfds; else the `/proc` poll covers it).
    pub(super) fn watch(&mut self, id: u32, pid: u32) {
        let fd = i32::try_from(pid)
            .ok()
            .and_then(rustix::process::Pid::from_raw)
            .and_then(|p| {
                rustix::process::pidfd_open(p, rustix::process::PidfdFlags::empty()).ok()
            });
        if let Some(slot) = self.fds.get_mut(id as usize) {
            *slot = fd;
        }
    }

    /// Stops watching robot `id`.
    pub(super) fn forget(&mut self, id: u32) {
        if let Some(slot) = self.fds.get_mut(id as usize) {
            *slot = None;
        }
    }

    /// Whether every robot watched has a descriptor (else the world polls `/proc`).
    pub(super) fn complete(&self, roster: &swarm_common::wire::Roster) -> bool {
        roster
            .ids()
            .all(|id| self.fds.get(id as usize).is_some_and(Option::is_some))
    }

    /// Sleeps up to `timeout`, waking the moment a watched process exits; true if one did.
    pub(super) fn sleep(&self, timeout: Duration) -> bool {
        let mut polls: Vec<rustix::event::PollFd<'_>> = self
            .fds
            .iter()
            .flatten()
            .map(|fd| rustix::event::PollFd::new(fd, rustix::event::PollFlags::IN))
            .collect();
        let t = rustix::event::Timespec {
            tv_sec: i64::try_from(timeout.as_secs()).unwrap_or(i64::MAX),
            tv_nsec: i64::from(timeout.subsec_nanos()),
        };
        // An error is a signal interrupting the sleep: the caller's loop checks what it must.
        rustix::event::poll(&mut polls, Some(&t)).is_ok_and(|n| n > 0)
    }
}

/// A coordinate beyond this is not a robot on a plane (metres, radians).
const ABSURD: f64 = 1e9;

/// Whether `pid` is a live process (not a zombie): reading `/proc` is a few microseconds.
pub(super) fn process_alive(pid: u32) -> bool {
    pid != 0
        && std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|s| swarm_common::procstat::alive(&s))
}

/// Milliseconds since the Unix epoch, to line detections up with faults injected elsewhere.
pub(super) fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

/// Why a pose cannot be taken, if it cannot.
pub(super) fn implausible(
    p: &swarm_common::wire::PoseMsg,
    previous: &swarm_common::wire::PoseMsg,
) -> Option<String> {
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

impl Lockstep<'_> {
    /// Takes robot `id` out of the roster for `kind` (`died`, `hung`, `quarantined`).
    pub(super) fn evict(&mut self, tick: u64, id: u32, kind: &str, detail: String) {
        if !self.roster.contains(id) {
            return;
        }
        self.roster.remove(id);
        self.pidfds.forget(id);
        eprintln!(
            "swarm-world: '{}' tick {tick}: robot {id} {kind} ({detail}); evicted",
            self.opts.swarm
        );
        self.events.push(Event {
            tick,
            id,
            kind: kind.to_owned(),
            detail,
        });
        self.events.push(Event {
            tick,
            id,
            kind: "evicted".to_owned(),
            detail: format!("{kind}; out of the roster from tick {}", tick + 1),
        });
        if kind == "died" {
            // Its stale iceoryx2 resources go in the background: removing them takes 3–30 ms
            // (research/iceoryx2.md §3.2), which would stall the whole swarm for a tick.
            let swarm = self.opts.swarm.clone();
            self.cleanups.push(std::thread::spawn(move || {
                let _ = crate::clean::inspect(&swarm, true);
            }));
        }
    }

    /// Evicts every roster robot that has not answered tick `tick` and whose process is gone;
    /// returns how many.
    pub(super) fn evict_dead(
        &mut self,
        tick: u64,
        tick_start: Instant,
        only_unanswered: bool,
    ) -> usize {
        let dead: Vec<u32> = self
            .roster
            .ids()
            .filter(|&id| !only_unanswered || self.answered[id as usize] & super::DONE_IN == 0)
            .filter(|&id| !process_alive(self.pids[id as usize]))
            .collect();
        for &id in &dead {
            let pid = self.pids[id as usize];
            let detail = format!(
                "process {pid} gone; noticed {:.1} ms into the tick, liveness polled every {} ms; unix_ms={:.1}",
                tick_start.elapsed().as_secs_f64() * 1e3,
                LIVENESS_POLL.as_millis(),
                unix_ms()
            );
            self.evict(tick, id, "died", detail);
        }
        dead.len()
    }

    /// At the tick deadline: robots still silent are dead or hung.
    pub(super) fn evict_late(&mut self, tick: u64, tick_start: Instant, budget: Duration) {
        self.evict_dead(tick, tick_start, true);
        let hung: Vec<u32> = self
            .roster
            .ids()
            .filter(|&id| self.answered[id as usize] & super::DONE_IN == 0)
            .collect();
        for id in hung {
            let detail = format!(
                "process {} alive but silent for {} ms (the tick deadline); unix_ms={:.1}",
                self.pids[id as usize],
                budget.as_millis(),
                unix_ms()
            );
            self.evict(tick, id, "hung", detail);
        }
    }
}
