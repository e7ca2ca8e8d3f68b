//! The multi-process backend: the world is the clock of a swarm of `swarm-agent` processes.
//!
//! Tick `k` (DESIGN.md §4): the world publishes `Tick { k, roster }` and wakes the agents; each
//! reads its peers' poses for step `k`, steps, publishes its pose for `k + 1` and signals `done`.
//! The world waits, with a deadline, until it holds a pose for `k + 1` from every robot in the
//! roster, then records the step. The `done` events only wake it: the poses are the truth, so a
//! spurious or coalesced wake-up can never complete a tick.

use std::time::{Duration, Instant};

use anyhow::bail;
use swarm_common::config::{Config, RngMode};
use swarm_common::digest::TrajectoryDigest;
use swarm_common::metrics::{Observation, SwarmMetrics};
use swarm_common::sim::{id_of, model_behaviours};
use swarm_common::state::Behaviour;
use swarm_common::wire::agent_to_world::flags;
use swarm_common::wire::monitor::{control, world_state};
use swarm_common::wire::world_to_agent::command;
use swarm_common::wire::{
    Announcement, PoseMsg, Roster, StatusMsg, TickMsg, Topology, service_names,
};

mod admission;
mod faults;

use crate::UsageError;
use crate::pace::Pace;
use crate::recorder::{self, Recorder};
use crate::spawn::Agents;
use crate::summary::{Event, RunSummary};
use crate::world_link::{WorldLink, ipc};

/// How a multi-process run is set up.
#[derive(Clone, Debug)]
pub struct ProcessOptions {
    /// Swarm name: every service lives under `swarm/<name>/`.
    pub swarm: String,
    /// How agents read their peers.
    pub topology: Topology,
    /// Start the agents from this process.
    pub spawn_agents: bool,
    /// Ticks per wall second, if paced.
    pub rate: Option<f64>,
    /// Stop after `config.steps` (else run until SIGINT/SIGTERM).
    pub bounded: bool,
    /// How long a tick may take before the robots that did not answer are reported.
    pub tick_deadline: Duration,
    /// How long to wait for every agent to join.
    pub join_timeout: Duration,
    /// Print a status line to stderr once a second.
    pub progress: bool,
    /// Write a run record here.
    pub record: Option<std::path::PathBuf>,
}

/// Extra time the first ticks get: connections between N publishers and N subscribers form on
/// the first sends, which takes about a second at N = 64 (research/iceoryx2.md §2.3).
const FIRST_TICKS_GRACE: Duration = Duration::from_secs(20);

/// How often the world tells monitors how it is doing.
const STATUS_PERIOD: Duration = Duration::from_millis(100);

/// The robot's pose for the tick arrived.
const POSE_IN: u8 = 1;
/// The robot's `done` for the tick arrived.
const DONE_IN: u8 = 2;
/// Both.
const ANSWERED: u8 = POSE_IN | DONE_IN;

/// Sets `bit` for robot `id`; true if it was not set before.
fn mark(answered: &mut [u8], id: u32, bit: u8) -> bool {
    let Some(a) = answered.get_mut(id as usize) else {
        return false;
    };
    let fresh = *a & bit == 0;
    *a |= bit;
    fresh
}

pub(crate) fn session_id() -> u64 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    #[allow(clippy::cast_possible_truncation)]
    let t = t as u64;
    t ^ (u64::from(std::process::id()) << 32)
}

/// Runs `cfg` with one `swarm-agent` process per robot.
pub fn run_processes(cfg: &Config, opts: &ProcessOptions) -> anyhow::Result<RunSummary> {
    if cfg.rng != RngMode::PerRobot {
        return Err(UsageError(
            "--backend processes needs --rng per-robot: the dissertation's shared stream exists only in-process".into(),
        )
        .into());
    }
    if !cfg.model.is_interacting() {
        return Err(UsageError(format!(
            "--backend processes runs the flock and pair models; {} runs in-process only",
            cfg.model.name()
        ))
        .into());
    }
    service_names::validate(&opts.swarm).map_err(|e| UsageError(e.to_string()))?;
    let n = cfg.robots.len();
    let announcement = Announcement {
        session: session_id(),
        world_pid: std::process::id(),
        topology: opts.topology,
        bounded: opts.bounded,
        config: cfg.clone(),
    };
    let link = WorldLink::create(&opts.swarm, n, &announcement.to_bytes(), opts.topology)?;
    let mut agents = if opts.spawn_agents {
        Agents::spawn(&opts.swarm, (0..n).map(id_of))?
    } else {
        Agents::default()
    };
    let mut run = Lockstep::new(cfg, &announcement, link, opts);
    if let Some(path) = &opts.record {
        run.recorder = Some(Recorder::create(path, cfg, "processes")?);
    }
    let result = run.join(&mut agents).and_then(|()| run.run(&mut agents));
    run.stop();
    agents.reap(Duration::from_secs(2));
    for c in run.cleanups.drain(..) {
        let _ = c.join();
    }
    // Whatever a killed agent left is removed now, not by the next user of the host.
    let _ = crate::clean::inspect(&opts.swarm, true);
    result?;
    let summary = run.summary();
    if let Some(mut r) = run.recorder.take() {
        r.events(&run.events)?;
        r.finish(summary.steps, &summary.trajectory_digest)?;
    }
    Ok(summary)
}

/// The world's side of one run.
struct Lockstep<'a> {
    cfg: &'a Config,
    opts: &'a ProcessOptions,
    session: u64,
    link: WorldLink,
    roster: Roster,
    /// Latest pose per robot id (index 0 unused).
    current: Vec<PoseMsg>,
    next: Vec<Option<PoseMsg>>,
    /// Per robot id, which of [`POSE_IN`] and [`DONE_IN`] arrived this tick.
    answered: Vec<u8>,
    /// Per robot id, the agent's process id (from its poses).
    pids: Vec<u32>,
    /// What happened to robots, in order.
    events: Vec<Event>,
    /// The run record, if one is written.
    recorder: Option<Recorder>,
    /// A process descriptor per robot, to hear deaths while sleeping.
    pidfds: faults::PidWatch,
    /// Background removals of dead agents' resources, joined before the world exits.
    cleanups: Vec<std::thread::JoinHandle<()>>,
    /// Per robot id, a pending join request: (tick seen, when, pid).
    requests: Vec<Option<(u64, Instant, u32)>>,
    metrics: SwarmMetrics,
    digest: TrajectoryDigest,
    step: u64,
    started: Option<Instant>,
    wall: Duration,
}

impl<'a> Lockstep<'a> {
    fn new(cfg: &'a Config, a: &Announcement, link: WorldLink, opts: &'a ProcessOptions) -> Self {
        let n = cfg.robots.len();
        let mut current = vec![PoseMsg::default(); n + 1];
        let mut digest = TrajectoryDigest::default();
        for (i, p) in cfg.robots.iter().enumerate() {
            current[i + 1] = PoseMsg {
                session: a.session,
                id: id_of(i),
                x: p.x,
                y: p.y,
                theta: p.theta,
                // The original's placeholder state at step 0.
                behaviour: u8::try_from(Behaviour::Free.index()).expect("4 behaviours"),
                ..PoseMsg::default()
            };
            digest.add(0, id_of(i), p.x, p.y, p.theta);
        }
        Self {
            cfg,
            opts,
            session: a.session,
            link,
            roster: Roster::full(n),
            current,
            next: vec![None; n + 1],
            answered: vec![0; n + 1],
            pids: vec![0; n + 1],
            events: Vec::new(),
            requests: vec![None; n + 1],
            cleanups: Vec::new(),
            recorder: None,
            pidfds: faults::PidWatch::new(n),
            metrics: SwarmMetrics::new(n, cfg.r_conv()),
            digest,
            step: 0,
            started: None,
            wall: Duration::ZERO,
        }
    }

    /// Waits until every robot of the roster has published its step-0 pose and signalled it.
    fn join(&mut self, agents: &mut Agents) -> anyhow::Result<()> {
        let n = self.cfg.robots.len();
        let deadline = Instant::now() + self.opts.join_timeout;
        self.answered.fill(0);
        let mut count = 0;
        let mut said = false;
        let waiting_since = Instant::now();
        while count < n {
            self.link.serve_announcement();
            if self.link.termination_requested() {
                bail!("interrupted while waiting for agents ({count} of {n} joined)");
            }
            if let Some((id, status)) = agents.exited() {
                bail!(
                    "agent {id} exited ({status}) before joining swarm '{}'",
                    self.opts.swarm
                );
            }
            if Instant::now() >= deadline {
                let missing = self.unanswered();
                bail!(
                    "only {count} of {n} agents joined swarm '{}' within {:.0} s (missing: {missing})",
                    self.opts.swarm,
                    self.opts.join_timeout.as_secs_f64(),
                );
            }
            // Agents started by a script usually join within milliseconds; say something only
            // when they do not.
            if !said && !self.opts.spawn_agents && waiting_since.elapsed() > Duration::from_secs(1)
            {
                eprintln!(
                    "swarm-world: waiting for {n} agents on swarm '{}' (start them with `swarm-agent --swarm {} --id I`)",
                    self.opts.swarm, self.opts.swarm
                );
                said = true;
            }
            let pace = Pace::new(self.opts.rate, 0);
            self.publish_status(world_state::WAITING, &pace, 0.0);
            count += self.wait_signals(Duration::from_millis(20))?;
        }
        self.take_poses(0, "joined")?;
        for id in 1..=n {
            let pid = self.next[id].map_or(0, |p| p.pid);
            self.pids[id] = pid;
            self.current[id].pid = pid;
            self.pidfds.watch(id_of(id - 1), pid);
            self.events.push(Event {
                tick: 0,
                id: id_of(id - 1),
                kind: "joined".into(),
                detail: format!("process {pid}"),
            });
        }
        self.write_record(0)
    }

    /// Blocks until agents signal `done` or `timeout` passes; returns how many roster robots
    /// signalled for the first time this tick.
    fn wait_signals(&mut self, timeout: Duration) -> anyhow::Result<usize> {
        let (answered, roster) = (&mut self.answered, &self.roster);
        let mut fresh = 0;
        let waited = self.link.wait_done(timeout, |id| {
            // Everyone is marked (an admission waits for a newcomer's signal); only the roster
            // counts toward the tick.
            let new = mark(answered, id, DONE_IN);
            if roster.contains(id) {
                fresh += usize::from(new);
            }
        });
        if let Err(e) = waited {
            // A signal interrupts the wait; that is a request to stop, not a failure.
            if !self.link.termination_requested() {
                return Err(e);
            }
        }
        Ok(fresh)
    }

    /// Takes the poses for `step` once every robot has signalled. An agent signals `done` only
    /// after its send has delivered the pose to every subscriber, so after the last `done` all
    /// poses are in, here and at every peer; draining earlier would only repeat the work (and
    /// would see poses the peers may not have yet).
    fn take_poses(&mut self, step: u64, what: &str) -> anyhow::Result<()> {
        while let Some(s) = self
            .link
            .poses_in
            .receive()
            .map_err(ipc("cannot receive poses"))?
        {
            if s.session != self.session {
                continue;
            }
            if !self.roster.contains(s.id) {
                self.note_request(&s);
                continue;
            }
            if s.step != step {
                continue;
            }
            if s.flags & flags::PEER_FAULT != 0 {
                bail!(
                    "robot {} could not step to {step}: a peer's pose was missing or for the wrong step",
                    s.id
                );
            }
            if let Some(reason) = faults::implausible(&s, &self.current[s.id as usize]) {
                self.evict(self.step, s.id, "quarantined", reason);
                continue;
            }
            self.next[s.id as usize] = Some(*s);
            mark(&mut self.answered, s.id, POSE_IN);
        }
        let silent: Vec<u32> = self
            .roster
            .ids()
            .filter(|&id| self.answered[id as usize] != ANSWERED)
            .collect();
        for id in silent {
            if step == 0 {
                bail!("robot {id} {what} without a pose for step 0");
            }
            self.evict(
                self.step,
                id,
                "quarantined",
                format!("{what} without a pose for step {step}"),
            );
        }
        Ok(())
    }

    /// The roster robots that have not fully answered, for messages.
    fn unanswered(&self) -> String {
        let ids: Vec<String> = self
            .roster
            .ids()
            .filter(|&i| self.answered[i as usize] != ANSWERED)
            .map(|i| i.to_string())
            .collect();
        if ids.len() > 10 {
            format!("{}, …", ids[..10].join(", "))
        } else {
            ids.join(", ")
        }
    }

    fn run(&mut self, agents: &mut Agents) -> anyhow::Result<()> {
        let start = Instant::now();
        self.started = Some(start);
        let mut pace = Pace::new(self.opts.rate, 0);
        // Checking every robot costs a few microseconds each; keep it under 1% of a core.
        let idle_period =
            faults::LIVENESS_POLL.max(Duration::from_micros(20 * self.cfg.robots.len() as u64));
        let mut idle_check = Instant::now();
        let mut last_print = Instant::now();
        let mut last_status = (Instant::now(), 0u64);
        self.publish_status(world_state::RUNNING, &pace, 0.0);
        let result = loop {
            if self.opts.bounded && self.step >= self.cfg.steps {
                break Ok(());
            }
            if self.link.termination_requested() || !self.obey_monitors(&mut pace) {
                break Ok(());
            }
            // Between ticks too, a robot killed while the swarm sleeps is found at once: by its
            // pidfd waking the sleep, or (without pidfds) by reading /proc every idle period.
            let watched = self.pidfds.complete(&self.roster);
            if !watched && idle_check.elapsed() >= idle_period {
                idle_check = Instant::now();
                self.evict_dead(self.step, idle_check, false);
            }
            // Whatever the world is doing (ticking, pacing, paused, waiting for rejoins), the
            // monitors hear from it every status period.
            let since = last_status.0.elapsed();
            if since >= STATUS_PERIOD {
                let rate = (self.step - last_status.1) as f64 / since.as_secs_f64();
                let state = if pace.is_paused() {
                    world_state::PAUSED
                } else {
                    world_state::RUNNING
                };
                self.publish_status(state, &pace, rate);
                last_status = (Instant::now(), self.step);
            }
            if self.roster.is_empty() {
                // Every robot is gone: no tick until one comes back.
                self.wait_for_rejoins()?;
                continue;
            }
            if pace.is_paused() {
                self.idle(STATUS_PERIOD / 2, watched, idle_period);
                continue;
            }
            let wait = pace.wait_for(self.step);
            if !wait.is_zero() {
                // Sleep in slices so a termination request or a monitor is heard promptly.
                self.idle(wait.min(STATUS_PERIOD / 2), watched, idle_period);
                continue;
            }
            match self.tick(agents) {
                Ok(true) => {}
                Ok(false) => break Ok(()),
                Err(e) => break Err(e),
            }
            if self.opts.progress && last_print.elapsed() >= Duration::from_secs(1) {
                self.print_status(start.elapsed().saturating_sub(pace.paused_total()));
                last_print = Instant::now();
            }
        };
        self.wall = start.elapsed().saturating_sub(pace.paused_total());
        self.publish_status(world_state::FINISHED, &pace, 0.0);
        result
    }

    /// Sleeps between ticks for up to `slice`; with every robot's pidfd watched the sleep ends
    /// the moment one dies, and costs nothing otherwise.
    fn idle(&mut self, slice: Duration, watched: bool, fallback: Duration) {
        if watched {
            if self.pidfds.sleep(slice) {
                self.evict_dead(self.step, Instant::now(), false);
            }
        } else {
            std::thread::sleep(slice.min(fallback));
        }
    }

    /// Applies the monitors' requests; false if one asked to stop the run.
    fn obey_monitors(&mut self, pace: &mut Pace) -> bool {
        for c in self.link.controls() {
            if c.session != self.session {
                continue;
            }
            match c.command {
                control::PAUSE => pace.pause(),
                control::RESUME => pace.resume(self.step),
                control::SET_RATE => pace.set_rate(c.rate_hz, self.step),
                control::STOP => return false,
                _ => {}
            }
            let state = if pace.is_paused() {
                world_state::PAUSED
            } else {
                world_state::RUNNING
            };
            self.publish_status(state, pace, 0.0);
        }
        true
    }

    fn publish_status(&self, state: u32, pace: &Pace, ticks_per_s: f64) {
        // A monitor that attaches late needs the announcement too.
        self.link.serve_announcement();
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        self.link.status(&StatusMsg {
            session: self.session,
            tick: self.step,
            state,
            robots: count(self.cfg.robots.len()),
            alive: count(self.roster.len()),
            joined: count(self.answered.iter().filter(|&&a| a & DONE_IN != 0).count()),
            rate_hz: pace.rate_hz().unwrap_or(0.0),
            ticks_per_s,
            dt_s: self.cfg.dt_s,
        });
    }

    /// Runs one tick; `Ok(false)` if a termination request cut it short.
    fn tick(&mut self, agents: &mut Agents) -> anyhow::Result<bool> {
        let k = self.step;
        self.admit_pending(k)?;
        let msg = TickMsg {
            session: self.session,
            tick: k,
            command: command::STEP,
            robots: u32::try_from(self.cfg.robots.len()).expect("robot count fits u32"),
            roster: self.roster,
        };
        self.answered.fill(0);
        self.next.iter_mut().for_each(|p| *p = None);
        self.link.tick(&msg)?;
        let budget = if k < 3 {
            self.opts.tick_deadline.max(FIRST_TICKS_GRACE)
        } else {
            self.opts.tick_deadline
        };
        let tick_start = Instant::now();
        let deadline = tick_start + budget;
        let mut signalled = 0;
        let mut last_check = tick_start;
        while signalled < self.roster.len() {
            if self.link.termination_requested() {
                return Ok(false);
            }
            let now = Instant::now();
            if now >= deadline {
                self.evict_late(k, tick_start, budget);
                break;
            }
            signalled += self.wait_signals((deadline - now).min(faults::LIVENESS_POLL))?;
            if last_check.elapsed() >= faults::LIVENESS_POLL {
                last_check = Instant::now();
                self.evict_dead(k, tick_start, true);
            }
        }
        let _ = agents;
        self.take_poses(k + 1, &format!("answered tick {k}"))?;
        self.record(k);
        self.write_record(k + 1)?;
        Ok(true)
    }

    fn record(&mut self, k: u64) {
        let n = self.cfg.robots.len();
        let mut obs = Vec::with_capacity(n);
        for id in 1..=n {
            // Robots out of the roster (evicted, not yet back) neither moved nor decided.
            obs.push(
                self.next[id]
                    .filter(|_| self.roster.contains(id_of(id - 1)))
                    .map(|next| {
                        let prev = self.current[id];
                        self.current[id] = next;
                        Observation {
                            pose: prev.state().pose,
                            separation: next.separation(),
                            behaviour: next.behaviour(),
                        }
                    }),
            );
        }
        self.metrics.observe_partial(k, &obs);
        self.step = k + 1;
        for id in self.roster.ids() {
            let p = &self.current[id as usize];
            self.digest.add(self.step, id, p.x, p.y, p.theta);
        }
        if self.link.snapshot_out.is_some() {
            let _ = self.link.snapshot(&self.current[1..]);
        }
    }

    /// Adds step `step` (every robot present) and the new events to the record.
    fn write_record(&mut self, step: u64) -> anyhow::Result<()> {
        let Some(r) = &mut self.recorder else {
            return Ok(());
        };
        let robots = self
            .roster
            .ids()
            .map(|id| {
                let p = &self.current[id as usize];
                recorder::robot(id, p.x, p.y, p.theta, p.behaviour())
            })
            .collect();
        r.step(step, robots)?;
        r.events(&self.events)
    }

    fn print_status(&self, elapsed: Duration) {
        let mut counts = [0usize; 4];
        for p in &self.current[1..] {
            counts[p.behaviour().index()] += 1;
        }
        let c = self.metrics.cohesion_summary();
        let states: Vec<String> = model_behaviours(self.cfg.model)
            .iter()
            .map(|b| format!("{} {}", b.name(), counts[b.index()]))
            .collect();
        eprintln!(
            "swarm-world: '{}' tick {} (t = {:.2} s), {:.0} ticks/s, {}/{} robots, {}, swarm radius {:.2} m",
            self.opts.swarm,
            self.step,
            self.step as f64 * self.cfg.dt_s,
            self.step as f64 / elapsed.as_secs_f64().max(1e-9),
            self.roster.len(),
            self.cfg.robots.len(),
            states.join(" "),
            c.final_radius
        );
    }

    /// Tells every agent the run is over.
    fn stop(&mut self) {
        let msg = TickMsg {
            session: self.session,
            tick: self.step,
            command: command::STOP,
            robots: u32::try_from(self.cfg.robots.len()).unwrap_or(0),
            roster: self.roster,
        };
        let _ = self.link.tick(&msg);
    }

    fn summary(&self) -> RunSummary {
        let mut s = RunSummary::from_metrics(
            self.cfg,
            self.step,
            self.digest,
            &self.metrics,
            "processes",
            self.wall.as_secs_f64(),
        );
        s.events.clone_from(&self.events);
        s
    }
}
