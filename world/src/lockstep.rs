//! The multi-process backend: the world is the clock of a swarm of `swarm-agent` processes.
//!
//! Tick `k` (ARCHITECTURE.md, "The lockstep"): the world publishes `Tick { k, roster }` and
//! wakes the agents; each reads its peers' poses for step `k`, steps, publishes its pose for
//! `k + 1` and signals `done`. The world waits, with a deadline, until it holds a pose for
//! `k + 1` from every robot in the roster, then records the step. The `done`s (counts on the
//! world's doorbell, `swarm_ipc::doorbell`) only wake it: the poses are the truth, so a spurious
//! or coalesced wake-up can never complete a tick.
//!
//! The parts own their state: `members::Members` (roster, poses, answers), `admission`
//! (rejoin requests), `faults::Faults` (liveness, evictions, events) and [`Pace`]; this file
//! only orders what they do.

use std::time::{Duration, Instant};

use anyhow::bail;
use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::run::config::Config;
use swarm_common::run::event::EventKind;
use swarm_common::run::metrics::Observation;
use swarm_common::run::observer::Observer;
use swarm_common::run::sim::model_behaviours;
use swarm_common::run::summary::RunSummary;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Command, Request, RunState};
use swarm_ipc::wire::{StatusMsg, TickMsg, Topology};
use swarm_ipc::world::WorldPorts;

mod admission;
mod checkpoint;
mod cleaner;
mod faults;
mod flocking;
mod members;
mod pidwatch;
mod recording;
mod start;
mod usage;
mod verdict;

use self::admission::Admission;
pub(crate) use self::checkpoint::WorldCheckpoint;
use self::checkpoint::{Pending, Resumed};
use self::faults::{Faults, LIVENESS_POLL};
use self::flocking::FlockingThread;
use self::members::Members;
use self::recording::roster_poses;
pub(crate) use self::start::resume_processes;
pub use self::start::run_processes;
use self::usage::UsageProbe;
use self::verdict::Verdict;
use crate::pace::{Pace, Refusals};
use crate::recorder::Recorder;
use crate::spawn::Agents;

/// How a multi-process run is set up.
#[derive(Clone, Debug)]
pub struct ProcessOptions {
    /// Swarm name: every service lives under `swarm/<name>/`.
    pub swarm: SwarmName,
    /// How agents read their peers.
    pub topology: Topology,
    /// Start the agents from this process.
    pub spawn_agents: bool,
    /// What to start for each robot (default: the `swarm-agent` beside this executable).
    pub agent_exe: Option<std::path::PathBuf>,
    /// What to start for the robots whose `[[robots]]` entry names its own `agent`, by id
    /// (checked and made absolute; empty: none does).
    pub robot_exes: Vec<Option<std::path::PathBuf>>,
    /// Ticks per wall second, if paced.
    pub rate: Option<f64>,
    /// Stop after `config.steps` (else run until SIGINT/SIGTERM).
    pub bounded: bool,
    /// How long a robot may stay silent in a tick before the world looks at what it is doing
    /// (and evicts it as hung only if it is stopped or idle).
    pub tick_deadline: Duration,
    /// How long to wait for every agent to join.
    pub join_timeout: Duration,
    /// Print a status line to stderr once a second.
    pub progress: bool,
    /// Write a run record here.
    pub record: Option<std::path::PathBuf>,
    /// Ticks between two checkpoints in the record (0: none).
    pub checkpoint_every: u64,
}

/// Extra time the first ticks get: connections between N publishers and N subscribers form on
/// the first sends, which takes about a second at N = 64.
const FIRST_TICKS_GRACE: Duration = Duration::from_secs(20);

/// The longest a robot that is working (using or waiting for a CPU) may stay silent in one tick
/// before it is evicted anyway: forty tick deadlines, and never less than 10 s.
fn hard_ceiling(tick_deadline: Duration) -> Duration {
    (tick_deadline * 40).max(Duration::from_secs(10))
}

/// Up to how many robots the world measures the flocking metrics on its own thread.
const FLOCKING_INLINE_UP_TO: usize = 32;

/// How often the world tells monitors how it is doing.
const STATUS_PERIOD: Duration = Duration::from_millis(100);

/// A number that identifies one run of a world.
pub fn session_id() -> u64 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    #[allow(clippy::cast_possible_truncation)]
    let t = t as u64;
    t ^ (u64::from(std::process::id()) << 32)
}

/// The world's side of one run.
struct Lockstep<'a> {
    cfg: &'a Config,
    opts: &'a ProcessOptions,
    session: u64,
    ports: WorldPorts,
    members: Members,
    admission: Admission,
    faults: Faults,
    pace: Pace,
    recorder: Option<Recorder>,
    /// The metrics, the digest and, for a recorded run, the record's rows.
    observer: Observer,
    /// The flocking metrics, taken out of the observer's to a thread of their own.
    flocking: Option<FlockingThread>,
    step: u64,
    wall: Duration,
    started: Instant,
    usage: Option<UsageProbe>,
    /// The poses of a tick as they arrive, kept to reuse the allocation.
    inbox: Vec<(swarm_ipc::wire::PoseMsg, swarm_ipc::world::SenderId)>,
    /// Poses ignored because they came from a publisher not bound to their robot.
    ignored_poses: u64,
    /// `done`s that arrived before their robot's pose, and were not believed.
    ignored_signals: u64,
    /// Each robot's observation of a tick, kept to reuse the allocation.
    obs: IdVec<Option<Observation>>,
    /// Why the run ended before its last step, if it did for a reason of its own.
    ended_early: Option<String>,
    /// Control requests refused (a rate out of range, an unknown request).
    refused: Refusals,
    /// The checkpoint under way, from its tick to the tick's end.
    pending: Option<Pending>,
    /// Checkpoints that could not be taken.
    lost_checkpoints: u64,
    /// Where the run was resumed from, if it was.
    resumed: Option<Resumed>,
    /// Whether the robots are joining (their publishers are bound as their poses come).
    joining: bool,
    /// The step this process started the run at (a resumed run's checkpoint, else 0).
    first_step: u64,
    /// The events published to monitors so far (a resumed run's old ones are not sent again).
    events_sent: usize,
}

impl<'a> Lockstep<'a> {
    fn new(
        cfg: &'a Config,
        session: u64,
        ports: WorldPorts,
        opts: &'a ProcessOptions,
        recorder: Option<Recorder>,
    ) -> Self {
        let n = cfg.robots.len();
        let members = Members::new(cfg, session);
        let mut observer = Observer::new(cfg.swarm_metrics());
        observer.poses(
            0,
            members.current().iter().map(|(id, p)| {
                let s = p.state();
                (id, s.pose, s.command.behaviour)
            }),
        );
        // A thread of their own only where they cost more than waking it: below, the world
        // measures them itself (at 4 robots the hand-over, a futex wake a tick, was a twentieth
        // of the world's time, and the woken thread took a CPU from the agents).
        let flocking = if n > FLOCKING_INLINE_UP_TO {
            observer.take_flocking().map(FlockingThread::start)
        } else {
            None
        };
        Self {
            cfg,
            opts,
            session,
            ports,
            members,
            admission: Admission::new(n),
            faults: Faults::new(&opts.swarm, n),
            pace: Pace::new(opts.rate, 0),
            recorder,
            observer,
            flocking,
            step: 0,
            wall: Duration::ZERO,
            started: Instant::now(),
            usage: None,
            inbox: Vec::with_capacity(4 * n),
            ignored_poses: 0,
            ignored_signals: 0,
            obs: IdVec::filled(n, None),
            ended_early: None,
            refused: Refusals::new(format!("swarm-world: '{}'", opts.swarm)),
            pending: None,
            lost_checkpoints: 0,
            resumed: None,
            joining: false,
            first_step: 0,
            events_sent: 0,
        }
    }

    /// Waits until every robot of the roster has published its pose for the run's first step
    /// (0, or a resumed run's checkpoint) and signalled it.
    fn join(&mut self, agents: &mut Agents) -> anyhow::Result<()> {
        let (n, step) = (self.members.roster().len(), self.step);
        self.joining = true;
        // Paced by the machine: the wait ends only after `join_timeout` in which no robot
        // joined, so a big swarm on a busy machine joins as slowly as it must.
        let mut deadline = Instant::now() + self.opts.join_timeout;
        self.members.begin_tick();
        let (mut count, mut joined, mut first) = (0, 0, true);
        let mut said = false;
        let waiting_since = Instant::now();
        while count < n {
            self.ports.serve_announcement();
            if self.ports.stop_requested() {
                bail!("interrupted while waiting for agents ({count} of {n} joined)");
            }
            if let Some((id, status)) = agents.exited() {
                bail!(
                    "agent {id} exited ({status}) before joining swarm '{}'",
                    self.opts.swarm
                );
            }
            if Instant::now() >= deadline {
                let signalled = self.members.signalled_in_roster();
                if signalled == n {
                    bail!(
                        "every agent of swarm '{}' signalled, but robot(s) {} sent no pose for step {step} in the last {:.0} s (agents of another run, or ones that did not take up the run's checkpoint)",
                        self.opts.swarm,
                        self.members.unposed_list(),
                        self.opts.join_timeout.as_secs_f64(),
                    );
                }
                // Joined and missing by one rule (signalled): the two lists add up to n.
                bail!(
                    "only {signalled} of {n} agents joined swarm '{}', none in the last {:.0} s (missing: {})",
                    self.opts.swarm,
                    self.opts.join_timeout.as_secs_f64(),
                    self.members.silent_list(),
                );
            }
            // Agents started by a script usually join within milliseconds; say something only
            // when they do not.
            if !said && !self.opts.spawn_agents && waiting_since.elapsed() > Duration::from_secs(1)
            {
                swarm_common::eline!(
                    "swarm-world: waiting for {n} agents on swarm '{}' (start them with `swarm-agent --swarm {} --id I`)",
                    self.opts.swarm,
                    self.opts.swarm
                );
                said = true;
            }
            self.publish_status(RunState::Waiting, 0.0);
            self.members
                .wait_signals(&self.ports, Duration::from_millis(20))?;
            if self.members.signalled_in_roster() == n {
                count = self.confirm_signals(step, &mut first)?;
            }
            let now_joined = self.members.signalled_in_roster();
            if now_joined > joined {
                joined = now_joined;
                deadline = Instant::now() + self.opts.join_timeout;
            }
        }
        self.take_poses(step, None)?;
        self.joining = false;
        let ids: Vec<RobotId> = self.members.roster().ids().collect();
        for id in ids {
            let Some(p) = self.members.next(id) else {
                continue;
            };
            let held = self.members.current()[id];
            if self.resumed.is_some() && !p.same_place(&held.state().pose) {
                bail!(
                    "robot {id} joined the resumed run at ({}, {}, {}), but the checkpoint has it at ({}, {}, {})",
                    p.x,
                    p.y,
                    p.theta,
                    held.x,
                    held.y,
                    held.theta
                );
            }
            self.members.joined(id, p.pid);
            self.faults.watch(id, p.pid);
            let detail = match self.resumed {
                Some(_) => format!(
                    "process {}, resumed from the checkpoint of step {step}",
                    p.pid
                ),
                None => format!("process {}", p.pid),
            };
            self.faults.log(step, id, EventKind::Joined, detail);
        }
        self.ports
            .bindings(self.session, self.members.senders().values())?;
        self.usage = Some(UsageProbe::after_join(self.started, self.members.pids()));
        if self.recorder.is_some() {
            self.observer.keep_rows(roster_poses(&self.members));
        }
        self.write_record(step)
    }

    /// Takes the poses for `step` once every robot has signalled. An agent signals `done` only
    /// after its send has delivered the pose to every subscriber, so after the last `done` all
    /// poses are in, here and at every peer; draining earlier would only repeat the work (and
    /// would see poses the peers may not have yet).
    /// `tick` is the tick the poses answer (`None`: the join).
    fn take_poses(&mut self, step: u64, tick: Option<u64>) -> anyhow::Result<()> {
        // After a tick that every robot answered, the poses are in already.
        if self.members.answered_in_roster() < self.members.roster().len() {
            self.gather_poses(step)?;
        }
        let silent: Vec<RobotId> = self.members.unanswered().collect();
        let what = || tick.map_or_else(|| "joined".to_owned(), |k| format!("answered tick {k}"));
        for id in silent {
            if tick.is_none() {
                bail!("robot {id} {} without a pose for step {step}", what());
            }
            self.faults.evict(
                &mut self.members,
                self.step,
                id,
                EventKind::Quarantined,
                format!("{} without a pose for step {step}", what()),
            );
        }
        Ok(())
    }

    /// Once every roster robot has signalled: takes the poses for `step`, and returns how many
    /// roster robots have answered (pose and `done`). `first` is the first look of the tick,
    /// where the `done`s whose pose is not in yet are counted (see [`Members::unposed_dones`]).
    fn confirm_signals(&mut self, step: u64, first: &mut bool) -> anyhow::Result<usize> {
        self.gather_poses(step)?;
        if std::mem::take(first) {
            self.ignored_signals += self.members.unposed_dones() as u64;
        }
        Ok(self.members.answered_in_roster())
    }

    /// Takes every pose received for `step` from the publisher bound to its robot, and carries
    /// out the verdict on each (`verdict::judge`).
    fn gather_poses(&mut self, step: u64) -> anyhow::Result<()> {
        let mut inbox = std::mem::take(&mut self.inbox);
        inbox.clear();
        self.ports.drain_poses(|s, from| {
            if s.session == self.session {
                inbox.push((*s, from));
            }
        })?;
        for &(s, from) in &inbox {
            let known = verdict::Known {
                roster: self.members.roster(),
                senders: self.members.senders(),
                current: self.members.current(),
                joining: self.joining,
            };
            let ports = &self.ports;
            let judged = verdict::judge(&s, from, step, &known, |id| ports.agent_pid(id));
            if let Some((id, from)) = judged.bind {
                self.members.bind(id, from);
            }
            match judged.verdict {
                Verdict::Stranger | Verdict::Repeated => {}
                Verdict::Outsider(_) => self.admission.note(&s, self.members.roster(), self.step),
                Verdict::Unbound => self.ignored_poses += 1,
                Verdict::Gone(id, detail) => {
                    self.faults
                        .evict(&mut self.members, self.step, id, EventKind::Died, detail);
                }
                Verdict::PeerFault(id) => bail!(
                    "robot {id} could not step to {step}: a peer's pose was missing or for the wrong step"
                ),
                Verdict::Quarantine(id, reason) => self.faults.evict(
                    &mut self.members,
                    self.step,
                    id,
                    EventKind::Quarantined,
                    reason,
                ),
                Verdict::Accept(id) => self.members.accept(id, s),
            }
        }
        self.inbox = inbox;
        Ok(())
    }

    fn run(&mut self) -> anyhow::Result<RunSummary> {
        let start = Instant::now();
        let rate = self.opts.rate.or(self.resumed.and_then(|r| r.rate_hz));
        self.pace = Pace::new(rate, self.step);
        // Checking every robot costs a few microseconds each; keep it under 1% of a core.
        let idle_period =
            LIVENESS_POLL.max(Duration::from_micros(20 * self.cfg.robots.len() as u64));
        let mut idle_check = Instant::now();
        let mut last_print = Instant::now();
        let mut last_status = Instant::now();
        // The rate is ticks over the time between tick completions: counted from a status
        // sent just before a tick to one sent just after, ticks over wall time read 110 at a
        // pace of 100.
        let mut rate_from = (Instant::now(), self.step);
        let mut last_tick_at = Instant::now();
        self.publish_status(RunState::Running, 0.0);
        let mut empty_since: Option<Instant> = None;
        let result = loop {
            if self.opts.bounded && self.step >= self.cfg.steps {
                break Ok(());
            }
            if self.ports.stop_requested() || !self.obey_monitors() {
                break Ok(());
            }
            // Between ticks too, a robot killed while the swarm sleeps is found at once: by its
            // pidfd waking the sleep, or (without pidfds) by reading /proc every idle period.
            let watched = self.faults.all_watched(self.members.roster());
            if !watched && idle_check.elapsed() >= idle_period {
                idle_check = Instant::now();
                self.faults
                    .evict_dead(&mut self.members, self.step, idle_check, false);
            }
            // Whatever the world is doing (ticking, pacing, paused, waiting for rejoins), the
            // monitors hear from it every status period.
            if last_status.elapsed() >= STATUS_PERIOD {
                let ticks = self.step - rate_from.1;
                let span = last_tick_at.saturating_duration_since(rate_from.0);
                let rate = if ticks > 0 && !span.is_zero() {
                    ticks as f64 / span.as_secs_f64()
                } else {
                    0.0
                };
                self.publish_status(self.state(), rate);
                last_status = Instant::now();
                if ticks > 0 {
                    rate_from = (last_tick_at, self.step);
                }
            }
            if self.members.roster().is_empty() {
                // Every robot is gone: no tick until one comes back, and no waiting for good
                // either: the run ends once none has come back for as long as a join may take.
                let since = *empty_since.get_or_insert_with(Instant::now);
                if since.elapsed() >= self.opts.join_timeout {
                    self.ended_early = Some(format!(
                        "every robot was gone at step {} and none came back within the join timeout of {} s",
                        self.step,
                        self.opts.join_timeout.as_secs_f64()
                    ));
                    break Ok(());
                }
                self.wait_for_rejoins()?;
                continue;
            }
            empty_since = None;
            if self.pace.is_paused() {
                self.idle(STATUS_PERIOD / 2, watched, idle_period);
                continue;
            }
            let wait = self.pace.wait_for(self.step);
            if !wait.is_zero() {
                // Sleep in slices so a termination request or a monitor is heard promptly.
                self.idle(wait.min(STATUS_PERIOD / 2), watched, idle_period);
                continue;
            }
            match self.tick() {
                Ok(true) => last_tick_at = Instant::now(),
                Ok(false) => break Ok(()),
                Err(e) => break Err(e),
            }
            if self.opts.progress && last_print.elapsed() >= Duration::from_secs(1) {
                self.print_status(start.elapsed().saturating_sub(self.pace.paused_total()));
                last_print = Instant::now();
            }
        };
        self.wall = start.elapsed().saturating_sub(self.pace.paused_total());
        self.refused.sum_up();
        self.publish_status(RunState::Finished, 0.0);
        if let Some(track) = self.flocking.take().and_then(FlockingThread::finish) {
            self.observer.put_flocking(track);
        }
        result.map(|()| self.summary())
    }

    fn state(&self) -> RunState {
        if self.pace.is_paused() {
            RunState::Paused
        } else {
            RunState::Running
        }
    }

    /// Sleeps between ticks for up to `slice`; with every robot's pidfd watched the sleep ends
    /// the moment one dies, and costs nothing otherwise.
    fn idle(&mut self, slice: Duration, watched: bool, fallback: Duration) {
        if watched {
            if self.faults.sleep(slice) {
                self.faults
                    .evict_dead(&mut self.members, self.step, Instant::now(), false);
            }
        } else {
            std::thread::sleep(slice.min(fallback));
        }
    }

    /// Applies the monitors' requests; false if one asked to stop the run.
    fn obey_monitors(&mut self) -> bool {
        for c in self.ports.controls() {
            if c.session != self.session {
                continue;
            }
            match c.request() {
                Ok(Request::Pause) => self.pace.pause(),
                Ok(Request::Resume) => self.pace.resume(self.step),
                Ok(Request::SetRate) => {
                    if let Err(why) = self.pace.set_rate(c.rate_hz, self.step) {
                        self.refused.refuse(&why);
                    }
                }
                Ok(Request::Stop) => return false,
                Err(unknown) => self.refused.refuse(&unknown),
            }
            self.publish_status(self.state(), 0.0);
        }
        true
    }

    fn publish_status(&self, state: RunState, ticks_per_s: f64) {
        // A monitor that attaches late needs the announcement too.
        self.ports.serve_announcement();
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        self.ports.status(&StatusMsg {
            session: self.session,
            tick: self.step,
            state: state.code(),
            robots: count(self.cfg.robots.len()),
            alive: count(self.members.roster().len()),
            joined: count(self.members.signalled_count()),
            rate_hz: self.pace.rate_hz().unwrap_or(0.0),
            ticks_per_s,
            dt_s: self.cfg.dt_s,
        });
    }

    fn tick_msg(&self, command: Command) -> TickMsg {
        TickMsg {
            session: self.session,
            tick: self.step,
            command: command.code(),
            robots: u32::try_from(self.cfg.robots.len()).unwrap_or(u32::MAX),
            roster: *self.members.roster(),
        }
    }

    /// Runs one tick; `Ok(false)` if a termination request cut it short.
    fn tick(&mut self) -> anyhow::Result<bool> {
        let k = self.step;
        self.admit_pending(k)?;
        self.members.begin_tick();
        self.ports.set_spin(self.agent_spin());
        let command = if self.checkpoints_at(k) {
            self.begin_checkpoint();
            Command::Save
        } else {
            Command::Step
        };
        self.ports.tick(&self.tick_msg(command))?;
        let first_look = if k < 3 {
            // Connections between the ports form on the first sends.
            self.opts.tick_deadline.max(FIRST_TICKS_GRACE)
        } else {
            self.faults.soft_deadline(self.opts.tick_deadline)
        };
        let hard = hard_ceiling(self.opts.tick_deadline).max(first_look);
        self.faults.begin_tick();
        let watched = self.faults.all_watched(self.members.roster());
        let tick_start = Instant::now();
        let mut next_look = tick_start + first_look;
        let (mut answered, mut first) = (0, true);
        let mut last_check = tick_start;
        while answered < self.members.roster().len() {
            if self.ports.stop_requested() {
                return Ok(false);
            }
            let now = Instant::now();
            if now >= next_look {
                let window = self.faults.evidence_window(first_look);
                self.faults
                    .judge_silent(&mut self.members, k, tick_start, (window, hard));
                next_look = now + first_look.min(hard.saturating_sub(tick_start.elapsed()));
                answered = self.members.answered_in_roster();
                continue;
            }
            let asked = (next_look - now).min(LIVENESS_POLL);
            self.members.wait_signals(&self.ports, asked)?;
            self.faults.waited(asked, now.elapsed());
            // Every roster robot has signalled: the poses are read (again, while one whose
            // `done` came first is still on its way, every poll).
            if self.members.signalled_in_roster() >= self.members.roster().len() {
                answered = self.confirm_signals(k + 1, &mut first)?;
            }
            // With every robot's pidfd, one poll over them says whether any died; only then is
            // /proc read (reading it for every silent robot every 2 ms was a third of the
            // world's time per tick at 64 robots).
            if last_check.elapsed() >= LIVENESS_POLL {
                last_check = Instant::now();
                if !watched || self.faults.sleep(Duration::ZERO) {
                    self.faults
                        .evict_dead(&mut self.members, k, tick_start, true);
                }
            }
        }
        self.faults.tick_took(tick_start.elapsed());
        self.take_poses(k + 1, Some(k))?;
        self.record(k);
        self.write_record(k + 1)?;
        self.end_checkpoint()?;
        Ok(true)
    }

    /// How long an agent that answered should spin for the next tick before it sleeps: a tick,
    /// while the world ticks back to back and a tick is short (a sleep and a wake-up per robot
    /// then cost more than the spin); nothing for longer ticks (at 256 robots the spinners
    /// only took the CPU from the robots still working: 107 ticks/s spinning 2 ms, 132 not
    /// spinning, against 1,090 and 644 at 64 robots with a spin of 0.5 ms) or when the pace
    /// leaves a gap between ticks.
    fn agent_spin(&self) -> Duration {
        // Read once: the environment is read under a lock, every tick that was a getenv.
        static FORCED: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
        let forced = FORCED.get_or_init(|| {
            std::env::var("SWARM_SPIN_US")
                .ok()
                .and_then(|v| v.parse().ok())
        });
        if let Some(us) = *forced {
            return Duration::from_micros(us);
        }
        let spin = self
            .faults
            .last_tick()
            .filter(|&t| t <= swarm_ipc::doorbell::MAX_SPIN)
            .unwrap_or(Duration::ZERO);
        match self.pace.rate_hz() {
            Some(hz) if Duration::from_secs_f64(1.0 / hz) > spin => Duration::ZERO,
            _ => spin,
        }
    }

    /// Admits every robot whose join request is ready, before tick `k`.
    fn admit_pending(&mut self, k: u64) -> anyhow::Result<()> {
        let ready = self.admission.take_ready(k, self.members.roster());
        for (id, request) in ready {
            // The kernel, not the request, says which process holds the robot's name.
            if self.ports.agent_pid(id) != Some(request.pid) {
                continue;
            }
            let resumed_from = self.members.current()[id].step;
            let Some((p, from)) = admission::confirm(
                &self.ports,
                &mut self.members,
                &mut self.admission,
                (self.session, request.pid),
                id,
                k,
            )?
            else {
                continue;
            };
            self.members.bind(id, from);
            // Before the tick the newcomer first takes part in: its peers take its resume pose
            // once they know its publisher.
            self.ports
                .bindings(self.session, self.members.senders().values())?;
            self.members.rejoin(id, p);
            self.faults.watch(id, p.pid);
            let detail = format!(
                "process {}, resumed at ({:.3}, {:.3}) from step {resumed_from}, {:.1} ms after its request; unix_ms={:.1}",
                p.pid,
                p.x,
                p.y,
                request.asked.elapsed().as_secs_f64() * 1e3,
                faults::unix_ms()
            );
            swarm_common::eline!(
                "swarm-world: '{}' tick {k}: robot {id} rejoined ({detail})",
                self.opts.swarm
            );
            self.faults.log(k, id, EventKind::Rejoined, detail);
            self.ports.snapshot(self.members.current().values())?;
        }
        Ok(())
    }

    /// With nobody in the roster there is nothing to tick: wait for join requests instead.
    fn wait_for_rejoins(&mut self) -> anyhow::Result<()> {
        self.members.wait_signals(&self.ports, LIVENESS_POLL)?;
        let (admission, members, session, step) =
            (&mut self.admission, &self.members, self.session, self.step);
        self.ports.drain_poses(|s, _| {
            if s.session == session {
                admission.note(s, members.roster(), step);
            }
        })?;
        self.admit_pending(self.step)
    }

    fn print_status(&self, elapsed: Duration) {
        let mut counts = [0usize; 4];
        for p in self.members.current().values() {
            counts[p.behaviour().index()] += 1;
        }
        let c = self.observer.metrics().cohesion_summary();
        let states: Vec<String> = model_behaviours(self.cfg.model)
            .iter()
            .map(|b| format!("{} {}", b.name(), counts[b.index()]))
            .collect();
        swarm_common::eline!(
            "swarm-world: '{}' tick {} (t = {:.2} s), {:.0} ticks/s, {}/{} robots, {}, swarm radius {:.2} m",
            self.opts.swarm,
            self.step,
            self.step as f64 * self.cfg.dt_s,
            self.step as f64 / elapsed.as_secs_f64().max(1e-9),
            self.members.roster().len(),
            self.cfg.robots.len(),
            states.join(" "),
            c.final_radius
        );
    }

    /// Tells every agent the run is over.
    fn stop(&mut self) {
        let _ = self.ports.tick(&self.tick_msg(Command::Stop));
    }

    fn summary(&self) -> RunSummary {
        let mut s = RunSummary::from_metrics(
            self.cfg,
            self.step,
            self.observer.digest(),
            self.observer.metrics(),
            swarm_common::run::summary::Backend::Processes,
            self.wall.as_secs_f64(),
        );
        s.ignored_poses = self.ignored_poses;
        s.ignored_signals = self.ignored_signals;
        // Each robot's law as its agent said it (a robot with a program of its own runs a law
        // the configuration does not know); the configuration's for one that never said.
        s.set_laws(|id| {
            let said = self.members.current()[id].law_name();
            if said.is_empty() {
                self.cfg.params_of(id).law.name().to_owned()
            } else {
                said
            }
        });
        // The wall time is this process's: so are the steps it is a rate of.
        let ran = self.step.saturating_sub(self.first_step);
        s.steps_per_second = ran as f64 / self.wall.as_secs_f64().max(1e-9);
        s.ended_early.clone_from(&self.ended_early);
        s.resources = self
            .usage
            .as_ref()
            .map(|u| u.finish(ran, self.members.roster(), self.members.pids()));
        s
    }
}
