//! Faults the world survives: a robot that died, hung past the tick deadline, or sent data that
//! cannot be true. Each is evicted from the roster at once, so from the next tick on nobody
//! counts it as a peer and its data never enters another robot's decision; each is recorded as
//! an event with how it was detected.

use std::collections::VecDeque;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::run::event::{Event, EventKind};
use swarm_ipc::liveness::{Activity, activity, process_alive};
use swarm_ipc::wire::service_names::SwarmName;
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
    swarm: SwarmName,
    pidfds: PidWatch,
    cleaner: Cleaner,
    /// What each robot that has not answered this tick was doing when it was first seen idle
    /// (asleep, using no CPU), and when: the start of the window of evidence.
    suspects: IdVec<Option<(Activity, Instant)>>,
    /// How long the recent ticks took.
    tick_times: VecDeque<Duration>,
    /// Their median, brought up to date every few ticks.
    median_tick: Duration,
    /// Ticks noted so far.
    ticks_noted: u64,
    /// How late the world's own timed waits of the recent ticks returned, the worst of each
    /// tick: how long a process that is ready to run waits for a CPU on this machine now.
    lags: VecDeque<Duration>,
    /// The worst lateness of the tick under way.
    tick_lag: Duration,
    /// What happened to robots, in order.
    pub(super) events: Vec<Event>,
}

/// Ticks whose median sets the soft deadline.
const RECENT_TICKS: usize = 31;

impl Faults {
    pub(super) fn new(swarm: &SwarmName, robots: usize) -> Self {
        Self {
            swarm: swarm.to_owned(),
            pidfds: PidWatch::new(robots),
            cleaner: Cleaner::new(swarm),
            suspects: IdVec::filled(robots, None),
            tick_times: VecDeque::with_capacity(RECENT_TICKS),
            median_tick: Duration::ZERO,
            ticks_noted: 0,
            lags: VecDeque::with_capacity(RECENT_TICKS),
            tick_lag: Duration::ZERO,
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
        if !members.evict(id) {
            return;
        }
        self.pidfds.forget(id);
        swarm_common::eline!(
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
            .roster()
            .ids()
            .filter(|&id| !only_silent || !members.signalled(id))
            .filter(|&id| !process_alive(members.pids()[id]))
            .collect();
        for &id in &dead {
            let detail = format!(
                "process {} gone; noticed {:.1} ms into the tick, liveness polled every {} ms; unix_ms={:.1}",
                members.pids()[id],
                tick_start.elapsed().as_secs_f64() * 1e3,
                LIVENESS_POLL.as_millis(),
                unix_ms()
            );
            self.evict(members, tick, id, EventKind::Died, detail);
        }
        dead.len()
    }

    /// The first look at silent robots comes this long into a tick: the deadline the user gave,
    /// or eight times the median of the recent ticks if that is longer, so a slow machine or a
    /// big swarm moves the first look out instead of evicting robots that are merely slow.
    pub(super) fn soft_deadline(&self, base: Duration) -> Duration {
        base.max(self.median_tick * 8)
    }

    /// How long the last tick took.
    pub(super) fn last_tick(&self) -> Option<Duration> {
        self.tick_times.back().copied()
    }

    /// Notes how long a tick took.
    pub(super) fn tick_took(&mut self, d: Duration) {
        if self.tick_times.len() == RECENT_TICKS {
            self.tick_times.pop_front();
            self.lags.pop_front();
        }
        self.tick_times.push_back(d);
        self.lags.push_back(std::mem::take(&mut self.tick_lag));
        // The median moves slowly; sorting the window every tick was a twentieth of the
        // world's time at 4 robots.
        self.ticks_noted += 1;
        if self.ticks_noted % 8 == 1 || self.tick_times.len() < RECENT_TICKS {
            let mut recent: Vec<Duration> = self.tick_times.iter().copied().collect();
            recent.sort_unstable();
            self.median_tick = recent[recent.len() / 2];
        }
    }

    /// Notes that a wait of the world's asked for `asked` and took `took`.
    pub(super) fn waited(&mut self, asked: Duration, took: Duration) {
        self.tick_lag = self.tick_lag.max(took.saturating_sub(asked));
    }

    /// How long a robot must be seen asleep, using no CPU, before that counts as evidence that
    /// it hung: `look` (the look's own interval), and never less than four times the longest
    /// the world itself has lately waited for a CPU. A process that waits for a lock held by
    /// one that waits for a CPU sleeps that long, working all the same.
    pub(super) fn evidence_window(&self, look: Duration) -> Duration {
        let lag = self.lags.iter().copied().fold(self.tick_lag, Duration::max);
        look.max(lag * 4)
    }

    /// Forgets what the silent robots of the last tick were doing.
    pub(super) fn begin_tick(&mut self) {
        self.suspects.fill(None);
    }

    /// Looks at every roster robot that has not answered tick `tick` (its pose and its `done`)
    /// and evicts it as hung only on evidence that it is not working: it is stopped (SIGSTOP, a
    /// tracer), or it has slept without using any CPU for the whole of `window`, or it has been
    /// silent past `hard` (a process spinning without answering). A robot that waits for a
    /// CPU, uses one or waits in the kernel is working: it is waited for. A process that is
    /// gone is evicted as dead. A robot asleep with its pose in has answered: its send, which
    /// comes before its `done`, is over, and a `done` that went astray is not held against it.
    pub(super) fn judge_silent(
        &mut self,
        members: &mut Members,
        tick: u64,
        tick_start: Instant,
        (window, hard): (Duration, Duration),
    ) {
        let unanswered: Vec<RobotId> = members.unanswered().collect();
        let waited_ms = tick_start.elapsed().as_secs_f64() * 1e3;
        for id in unanswered {
            let pid = members.pids()[id];
            let Some(now) = activity(pid) else {
                let detail = format!(
                    "process {pid} gone; noticed {waited_ms:.1} ms into the tick; unix_ms={:.1}",
                    unix_ms()
                );
                self.evict(members, tick, id, EventKind::Died, detail);
                continue;
            };
            let idle_since = match self.suspects[id] {
                Some((before, since)) if !now.working() && now.cpu_ns == before.cpu_ns => {
                    Some(since)
                }
                _ => {
                    // Working, or it used the CPU since: the window starts again.
                    self.suspects[id] = (!now.working()).then(|| (now, Instant::now()));
                    None
                }
            };
            let asleep = idle_since.is_some_and(|since| since.elapsed() >= window);
            if asleep && members.posed(id) {
                members.mark_signalled(id);
                continue;
            }
            let why = if now.stopped() {
                Some(format!("process {pid} stopped (state {})", now.state))
            } else if asleep {
                Some(format!(
                    "process {pid} asleep (state {}) and using no CPU for {:.0} ms",
                    now.state,
                    idle_since.map_or(0.0, |s| s.elapsed().as_secs_f64() * 1e3)
                ))
            } else if tick_start.elapsed() >= hard {
                Some(format!(
                    "process {pid} working (state {}) but silent past the {:.0} s ceiling",
                    now.state,
                    hard.as_secs_f64()
                ))
            } else {
                None
            };
            if let Some(why) = why {
                let detail = format!(
                    "{why}; silent {waited_ms:.0} ms into the tick; unix_ms={:.1}",
                    unix_ms()
                );
                self.evict(members, tick, id, EventKind::Hung, detail);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_eviction_takes_a_robot_out_once_and_logs_why_then_that_it_left() {
        let cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
        let mut members = Members::new(&cfg, 1);
        // A swarm name no test runs: nothing here asks for a sweep (only a death does).
        let mut faults = Faults::new(&"t-unit-evict".parse().unwrap(), 4);
        let two = RobotId::from_index(1);
        faults.evict(&mut members, 9, two, EventKind::Hung, "asleep".into());
        faults.evict(&mut members, 10, two, EventKind::Hung, "again".into());
        assert!(!members.roster().contains(two) && members.roster().len() == 3);
        let logged: Vec<(u64, EventKind)> =
            faults.events.iter().map(|e| (e.tick, e.kind)).collect();
        assert_eq!(logged, [(9, EventKind::Hung), (9, EventKind::Evicted)]);
        assert_eq!(
            faults.events[1].detail,
            "hung; out of the roster from tick 10"
        );
    }

    #[test]
    fn a_pose_that_cannot_be_true_says_why() {
        let at = |x: f64| PoseMsg {
            id: 1,
            x,
            ..PoseMsg::default()
        };
        assert_eq!(implausible(&at(1.0), &at(0.0)), None);
        assert!(
            implausible(&at(f64::NAN), &at(0.0))
                .unwrap()
                .starts_with("non-finite")
        );
        assert!(
            implausible(&at(2e9), &at(0.0))
                .unwrap()
                .starts_with("absurd")
        );
        assert!(
            implausible(&at(9e8), &at(0.0))
                .unwrap()
                .starts_with("jumped")
        );
        // Before a robot's first pose there is nothing to jump from.
        assert_eq!(implausible(&at(9e8), &PoseMsg::default()), None);
    }
}
