//! One robot of the swarm as its own OS process: it joins a swarm by name, reads the run's
//! configuration from the world, and on every tick reads its peers' poses, decides, moves with
//! the same per-robot step function as the in-process simulator, and publishes its pose.
//!
//! It is *not* a clock: the world (`swarm-world --backend processes`) paces every tick.
//!
//! ```no_run
//! # fn main() -> anyhow::Result<()> {
//! let args = swarm_agent::AgentArgs { swarm: "demo".parse()?, id: 1, domain: None };
//! swarm_agent::run(&args)?;
//! # Ok(())
//! # }
//! ```
//!
//! # Your own robot
//!
//! A robot that steers by a law of your own is this crate and one trait,
//! [`ControlLaw`]: implement it, and call [`main_with_law`] from `main`. The process joins a
//! swarm as `swarm-agent` does (`--swarm`, `--id`, `--domain`), with everything else the
//! built-in agent does: liveness, rejoin after eviction, resume after its world's death,
//! sensing (range, noise, delay, loss), the drive model and its limits. Only the decision at
//! each sampling step is yours. The law sees its peers as the robot perceives them, each with
//! its id, position, heading and distance ([`Neighbour`]), and answers with a command or a
//! point for the tracking controller to steer to ([`Decision`]).
//!
//! ```no_run
//! use swarm_agent::{ControlLaw, Decision, Situation};
//! use swarm_common::model::rng::Mt19937;
//! use swarm_common::model::state::Behaviour;
//!
//! /// Steer to the perceived centre of every peer.
//! struct ToTheCentre;
//!
//! impl ControlLaw for ToTheCentre {
//!     fn name(&self) -> &str {
//!         "to-the-centre"
//!     }
//!
//!     fn decide(&self, at: &Situation<'_>, _rng: &mut Mt19937) -> Decision {
//!         let n = at.peers.len().max(1) as f64;
//!         let (x, y) = at.peers.iter().fold((0.0, 0.0), |(x, y), p| {
//!             (x + p.position.x / n, y + p.position.y / n)
//!         });
//!         Decision::Target { behaviour: Behaviour::Attraction, x, y }
//!     }
//! }
//!
//! fn main() -> std::process::ExitCode {
//!     swarm_agent::main_with_law("to-the-centre", ToTheCentre)
//! }
//! ```
//!
//! The same law runs in-process with `swarm_common::run::sim::Simulation::with_law`, so that its
//! multi-process run can be checked against the in-process one by their digests.

mod peers;

use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Parser;
use swarm_common::model::id::RobotId;
use swarm_common::model::neighbours::{Gathered, Peers};
use swarm_common::model::params::ModelParams;
use swarm_common::model::rng::Mt19937;
use swarm_common::model::sensing::Perception;
use swarm_common::model::state::{Pose, RobotState};
use swarm_common::model::step::{LawFailure, step_checked};
use swarm_common::run::config::RngMode;
use swarm_common::run::metrics::RobotMetrics;
use swarm_common::run::resume::RobotCheckpoint;
use swarm_ipc::IpcError;
use swarm_ipc::agent::AgentPorts;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{AdmitMsg, Command, PoseMsg, Roster, TickMsg};

pub use swarm_common::model::law::{ControlLaw, Decision, Situation};
pub use swarm_common::model::neighbours::Neighbour;

/// Why an agent stopped.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// The transport failed, or refused the join (a bad name, an id taken or not in the run).
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// Bad usage the transport cannot see (an id of 0, a run agents cannot take part in).
    #[error("{0}")]
    Usage(String),
    /// The world went away during the run.
    #[error("the world of swarm '{swarm}' (pid {pid}) is gone")]
    WorldGone {
        /// The swarm.
        swarm: SwarmName,
        /// The world's process.
        pid: u32,
    },
    /// The lockstep broke.
    #[error("{0}")]
    Protocol(String),
    /// The robot's own law failed (it panicked or gave a command that is not finite): the
    /// robot left the swarm, which the world reports as a quarantine.
    #[error("{0}")]
    Law(String),
}

impl AgentError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            Self::Ipc(e) if e.is_usage() => 2,
            _ => 1,
        }
    }
}

/// A fault an agent can be told to commit, for fault-injection tests (the `rogue_agent`
/// fixture); a real agent runs with none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Publish a non-finite pose for this step (the pose sent during the tick before it)
    /// instead of the real one.
    NanAt(u64),
    /// Publish the pose for this step labelled with a wrong step.
    WrongStepAt(u64),
}
use peers::{Absent, PeerTable};

/// How long an agent waits for a world to appear, unless `SWARM_AGENT_WAIT_S` says otherwise.
pub const DEFAULT_WAIT_S: f64 = 10.0;

/// The longest an agent waits for its world: a day.
pub const MAX_WAIT_S: f64 = 86_400.0;

/// How long to wait for a world, from `SWARM_AGENT_WAIT_S` (`None`: unset): a number of
/// seconds from 0 to [`MAX_WAIT_S`], or a one-line usage error naming the value.
fn wait_from_env(value: Option<&str>) -> Result<Duration, AgentError> {
    let Some(text) = value else {
        return Ok(Duration::from_secs_f64(DEFAULT_WAIT_S));
    };
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| (0.0..=MAX_WAIT_S).contains(v))
        .map(Duration::from_secs_f64)
        .ok_or_else(|| {
            AgentError::Usage(format!(
                "SWARM_AGENT_WAIT_S={text}: the wait must be a number of seconds from 0 to {MAX_WAIT_S}"
            ))
        })
}

/// Silence after which the agent checks that the world still lives.
const LIVENESS_CHECK: Duration = Duration::from_millis(200);

/// How long an agent of the mesh waits for a peer's pose that is on its way before it reports
/// the pose missing: a peer preempted in the middle of its send (on a busy machine, for a few
/// scheduler slices) has answered the world already, and a `done` forged in its name can start
/// the tick before the send is through.
const IN_FLIGHT_WAIT: Duration = Duration::from_secs(2);

/// Where a tick puts this robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// Out of the swarm until admitted.
    Waiting,
    /// Takes part in the tick.
    Member,
    /// Was a member and is no longer.
    Evicted,
}

/// Where `tick` puts robot `id`, which is at `step` and has (`member`) or has not yet taken part
/// in a tick. A newcomer takes part from the tick it joined at: step 0 at the start of a run,
/// the tick of its admission after a restart. Its id in any other tick is its predecessor's
/// place: the world's last tick (kept as history) from before it noticed the death.
fn place(tick: &TickMsg, id: RobotId, member: bool, step: u64) -> Place {
    let listed = tick.roster.contains(id);
    match (member, listed) {
        (true, true) => Place::Member,
        (true, false) => Place::Evicted,
        (false, true) if tick.tick == step => Place::Member,
        (false, _) => Place::Waiting,
    }
}

/// `swarm-agent`: one robot. Everything else comes from the world.
#[derive(Debug, Clone, Parser)]
#[command(name = "swarm-agent", version, about, long_about = None, after_help =
    "Exit codes: 0 the world stopped the run, 1 runtime failure (no world, world gone), 2 bad usage \
     (bad name, id not in the run, id taken, a limit of the machine too low).\nSWARM_AGENT_WAIT_S sets how long to wait for a world to take the swarm's name (default 10); once a live world holds it, the agent waits as long as that world lives. When the world of a run with checkpoints dies, the agent waits as long again for a world that resumes the run (`swarm-world run --resume RECORD`) and joins it at its checkpoint; 0 makes it exit at once. An agent the world evicts (hung, cut off with its host) asks to join again.")]
pub struct AgentArgs {
    /// Name of the swarm to join.
    #[arg(long, value_name = "NAME")]
    pub swarm: SwarmName,
    /// This robot's id, from 1.
    #[arg(long, value_name = "I")]
    pub id: u32,
    /// The shared-memory domain of the swarm (default: the host's single domain).
    #[arg(long, value_name = "NAME", env = "SWARM_DOMAIN")]
    pub domain: Option<String>,
}

/// Runs the robot until the world stops the run.
pub fn run(args: &AgentArgs) -> Result<(), AgentError> {
    run_robot(args, None, None)
}

/// [`run`], committing `fault` on the way.
pub fn run_with_fault(args: &AgentArgs, fault: Option<Fault>) -> Result<(), AgentError> {
    run_robot(args, fault, None)
}

/// [`run`], steering by `law` instead of the law the run's configuration gives the robot. The
/// run must be of a flock (the other models have laws of their own).
pub fn run_with_law(args: &AgentArgs, law: impl ControlLaw + 'static) -> Result<(), AgentError> {
    let law: Arc<dyn ControlLaw> = Arc::new(law);
    run_robot(args, None, Some(&law))
}

fn run_robot(
    args: &AgentArgs,
    fault: Option<Fault>,
    law: Option<&Arc<dyn ControlLaw>>,
) -> Result<(), AgentError> {
    swarm_ipc::domain::select(args.domain.as_deref())?;
    let id = RobotId::new(args.id)
        .ok_or_else(|| AgentError::Usage("--id 0: robot ids start at 1".into()))?;
    let wait = wait_from_env(std::env::var("SWARM_AGENT_WAIT_S").ok().as_deref())?;
    let mut link = AgentPorts::join(&args.swarm, id, wait)?;
    loop {
        let session = link.announcement().session;
        // Only a run with checkpoints can be resumed: an agent of another has nothing to wait
        // for when its world dies.
        let resumable = link.announcement().checkpoint_every > 0 && !wait.is_zero();
        let mut robot = Robot::new(link, law.cloned())?;
        robot.fault = fault;
        let gone = match robot.run() {
            Err(gone @ AgentError::WorldGone { .. }) if resumable => gone,
            other => return other,
        };
        // The world died: its run can go on from a checkpoint (`run --resume`), and the robot
        // with it. Its ports on the dead world's services went with `run`, so that the new
        // world can make them anew; it waits for a world as it did at its start.
        swarm_common::eline!(
            "swarm-agent {id}: {gone}; waiting up to {:.1} s for a world that resumes the run",
            wait.as_secs_f64()
        );
        link = match AgentPorts::join(&args.swarm, id, wait) {
            Ok(link) => link,
            Err(IpcError::NoWorld { .. }) => return Err(gone),
            Err(e) => return Err(e.into()),
        };
        if link.announcement().resume.map(|r| r.session) != Some(session) {
            return Err(AgentError::Protocol(format!(
                "a world started another run on swarm '{}' instead of resuming this one",
                args.swarm
            )));
        }
    }
}

/// The robot's own state between ticks.
struct Robot {
    link: AgentPorts,
    id: RobotId,
    params: ModelParams,
    state: RobotState,
    step: u64,
    rng: Mt19937,
    metrics: RobotMetrics,
    peers: PeerTable,
    /// The distances to the peers of this step, kept to reuse the allocation.
    distances: Vec<f64>,
    /// What the robot makes of the poses it receives (`[sensing]`): the delay and the losses
    /// happen here, to what this process read, as they would in a robot's own sensing.
    perception: Perception,
    /// What it perceived at this step, kept to reuse the allocations.
    perceived: Gathered,
    pid: u32,
    fault: Option<Fault>,
    /// Whether sending its state for a checkpoint failed once (it is said once).
    save_failed: bool,
    /// The law of the robot's own program, if it is not the configuration's.
    law: Option<Arc<dyn ControlLaw>>,
    /// The name of the law it steers by, as every pose says it.
    law_name: [u8; swarm_ipc::wire::MAX_LAW_NAME],
}

impl Robot {
    fn new(link: AgentPorts, law: Option<Arc<dyn ControlLaw>>) -> Result<Self, AgentError> {
        let cfg = &link.announcement().config;
        if let Some(law) = &law
            && cfg.model != swarm_common::run::config::Model::Flock
        {
            return Err(AgentError::Usage(format!(
                "the law '{}' steers a flock; this run is of model {}",
                law.name(),
                cfg.model.name()
            )));
        }
        if cfg.rng != RngMode::PerRobot {
            return Err(AgentError::Usage(
                "agents need --rng per-robot (the shared stream exists only in-process)".into(),
            ));
        }
        if !cfg.model.is_interacting() {
            return Err(AgentError::Usage(format!(
                "model {} has no multi-process form",
                cfg.model.name()
            )));
        }
        let id = link.id();
        let start = &cfg.robots[id.index()];
        let state = RobotState::at(Pose {
            x: start.x,
            y: start.y,
            theta: start.theta,
        });
        let resumed = link.take_resumed();
        let state_then = match resumed.as_ref().and_then(|r| r.state.as_deref()) {
            Some(bytes) => Some(Self::resumed(&link, bytes)?),
            None => None,
        };
        let mut robot = Self {
            params: cfg.params_of(id),
            rng: Mt19937::per_robot(cfg.seed, id),
            perception: Perception::new(cfg.sensing, cfg.robots.len(), cfg.seed, id, 0),
            peers: PeerTable::new(link.announcement()),
            distances: Vec::with_capacity(cfg.robots.len()),
            perceived: Gathered::default(),
            metrics: RobotMetrics::default(),
            pid: std::process::id(),
            fault: None,
            save_failed: false,
            law_name: PoseMsg::law_field(match &law {
                Some(law) => law.name(),
                None => cfg.params_of(id).law.name(),
            }),
            law,
            state,
            step: 0,
            id,
            link,
        };
        if let Some(cp) = state_then {
            robot
                .peers
                .start_at(cp.step, resumed.map(|r| r.poses).unwrap_or_default());
            robot.state = cp.state;
            robot.step = cp.step;
            robot.rng = cp.rng;
            robot.metrics = cp.metrics;
            robot.perception = cp.perception;
        }
        Ok(robot)
    }

    /// The robot's state in the checkpoint a resumed run goes on from, checked against what
    /// the announcement says the checkpoint is.
    fn resumed(link: &AgentPorts, bytes: &[u8]) -> Result<RobotCheckpoint, AgentError> {
        let from = link.announcement().resume;
        let cp = RobotCheckpoint::decode(bytes).map_err(AgentError::Protocol)?;
        if Some((cp.session, cp.step)) != from.map(|r| (r.session, r.step)) || cp.id != link.id() {
            return Err(AgentError::Protocol(format!(
                "the resumed run gave robot {} the state of robot {} at step {}",
                link.id(),
                cp.id,
                cp.step
            )));
        }
        Ok(cp)
    }

    /// This robot's state at its step, for a checkpoint.
    fn checkpoint(&self) -> RobotCheckpoint {
        RobotCheckpoint {
            session: self.link.announcement().session,
            id: self.id,
            step: self.step,
            state: self.state,
            rng: self.rng.clone(),
            metrics: self.metrics.clone(),
            perception: self.perception.clone(),
        }
    }

    fn pose_msg(
        &self,
        flags: u8,
        sep: Option<swarm_common::model::potential::Separation>,
    ) -> PoseMsg {
        let s = self.state;
        PoseMsg {
            session: self.link.announcement().session,
            step: self.step,
            id: self.id.get(),
            pid: self.pid,
            behaviour: u8::try_from(s.command.behaviour.index()).expect("4 behaviours"),
            flags: flags
                | if sep.is_some() {
                    flags::HAS_SEPARATION
                } else {
                    0
                },
            reserved: [0; 6],
            x: s.pose.x,
            y: s.pose.y,
            theta: s.pose.theta,
            v: s.command.v,
            omega: s.command.omega,
            nearest: sep.map_or(0.0, |s| s.nearest),
            farthest: sep.map_or(0.0, |s| s.farthest),
            bsrt: self.metrics.counts(),
            switches: self.metrics.switches(),
            law: self.law_name,
        }
    }

    fn run(mut self) -> Result<(), AgentError> {
        // The join: the pose at step 0 (peers and monitor see it) and a `done` the world counts.
        self.link.publish(&self.pose_msg(flags::JOIN, None))?;
        // Whether this robot has been in a tick's roster: a newcomer waits for its admission,
        // a member that drops out of the roster was evicted.
        let mut member = false;
        let mut last_heard = Instant::now();
        let mut asked = Instant::now();
        let mut fault_reported = false;
        // The tick that evicted this robot, once one did: older admissions are stale.
        let mut evicted_at: Option<u64> = None;
        loop {
            if self.link.stop_requested() {
                return Ok(());
            }
            // Only a robot out of the roster asks to join, so only it can be admitted (a look
            // at the admissions each tick was one more receive per robot per tick).
            if !member
                && let Some(admit) = self.link.admission()?
                && evicted_at.is_none_or(|t| admit.tick >= t)
            {
                self.resume(&admit)?;
            }
            if let Some(tick) = self.link.latest_tick()? {
                last_heard = Instant::now();
                // Only the world publishes ticks: a code it cannot have meant is another
                // release's, and stepping on it would be a guess.
                match tick.order() {
                    Ok(Command::Stop) => return Ok(()),
                    Ok(Command::Step | Command::Save) => {}
                    Err(unknown) => {
                        return Err(AgentError::Protocol(format!(
                            "the world of swarm '{}' sent a tick with an {unknown}: use one release for the world and its agents",
                            self.link.swarm()
                        )));
                    }
                }
                match place(&tick, self.id, member, self.step) {
                    // Not admitted yet: keep waiting (a restart asks to rejoin with its JOIN).
                    Place::Waiting => {}
                    Place::Member => member = true,
                    Place::Evicted => {
                        // It hung, or its host was cut off, or it sent implausible data: it
                        // asks to join again, as a restarted agent would, and resumes where the
                        // world last saw it.
                        swarm_common::eline!(
                            "swarm-agent {}: evicted from swarm '{}' by tick {}; asking to join again",
                            self.id,
                            self.link.swarm(),
                            tick.tick
                        );
                        member = false;
                        evicted_at = Some(tick.tick);
                        // Admissions sent while it was a member were never read: they are old.
                        let _ = self.link.admission()?;
                        self.link.ask_to_join(&self.pose_msg(flags::JOIN, None));
                        asked = Instant::now();
                    }
                }
                if member && tick.tick > self.step {
                    return Err(AgentError::Protocol(format!(
                        "robot {} is at step {} but the world is at tick {}: it missed ticks",
                        self.id, self.step, tick.tick
                    )));
                }
                // An older tick is a repeated wake-up for one already answered.
                if member && tick.tick == self.step {
                    self.answer(&tick, &mut fault_reported)?;
                }
                // The next tick cannot come before the world has this answer: wait for it.
            }
            self.link.wait_for_wake(LIVENESS_CHECK);
            if !member && asked.elapsed() >= LIVENESS_CHECK {
                self.link.ask_to_join(&self.pose_msg(flags::JOIN, None));
                asked = Instant::now();
            }
            if last_heard.elapsed() >= LIVENESS_CHECK {
                if member {
                    self.link.repeat_last_pose();
                }
                if !self.link.world_alive() {
                    return Err(AgentError::WorldGone {
                        swarm: self.link.swarm().to_owned(),
                        pid: self.link.announcement().world_pid,
                    });
                }
                last_heard = Instant::now();
            }
        }
    }

    /// Takes up the robot where the world last saw it, and confirms with that pose.
    fn resume(&mut self, admit: &AdmitMsg) -> Result<(), AgentError> {
        let r = admit.resume;
        self.state = r.state();
        self.step = admit.tick;
        self.metrics = RobotMetrics::resume(r.bsrt, r.switches, r.behaviour());
        let cfg = &self.link.announcement().config;
        self.rng = Mt19937::per_robot_rejoined(cfg.seed, self.id, admit.tick);
        self.perception =
            Perception::new(cfg.sensing, cfg.robots.len(), cfg.seed, self.id, admit.tick);
        swarm_common::eline!(
            "swarm-agent {}: admitted at tick {}, resuming at ({:.3}, {:.3})",
            self.id,
            admit.tick,
            r.x,
            r.y
        );
        Ok(self
            .link
            .publish(&self.pose_msg(flags::ADMITTED, r.separation()))?)
    }

    /// Fills the peer table's positions for this step from the mesh: drains the peers' poses
    /// and, while one may still be on its way, drains again for up to [`IN_FLIGHT_WAIT`].
    /// `None` when every position is there.
    fn mesh_positions(&mut self, roster: &Roster) -> Result<Option<Absent>, AgentError> {
        let since = Instant::now();
        loop {
            let peers = &mut self.peers;
            self.link.drain_peers(|p| peers.offer(p))?;
            let absent = self.peers.positions(roster, self.id, self.step).err();
            match absent {
                Some(a)
                    if a.in_flight
                        && since.elapsed() < IN_FLIGHT_WAIT
                        && !self.link.stop_requested() => {}
                other => return Ok(other),
            }
            std::thread::yield_now();
        }
    }

    /// Takes the robot out of the swarm after its law `name` failed (`panic`, or a command that
    /// is not finite): it answers the tick with a pose the world quarantines, and stops.
    fn leave(&mut self, name: &str, why: &LawFailure) -> Result<(), AgentError> {
        let message = format!(
            "robot {}'s law '{name}' {why} at step {}: the robot leaves the swarm",
            self.id, self.step
        );
        let mut msg = self.pose_msg(0, None);
        msg.step = self.step + 1;
        msg.v = f64::NAN;
        self.link.answer(&msg)?;
        Err(AgentError::Law(message))
    }

    /// Steps from the tick's step to the next and publishes the pose, or reports why not.
    fn answer(&mut self, tick: &TickMsg, fault_reported: &mut bool) -> Result<(), AgentError> {
        // Before the pose: when the world holds every answer, it holds every state too.
        if tick.order() == Ok(Command::Save)
            && let Err(e) = self.link.save_state(&self.checkpoint().encode())
            && !self.save_failed
        {
            // The run goes on without this checkpoint (a far host's bridge has no state
            // service to send it on); the world says so.
            self.save_failed = true;
            swarm_common::eline!(
                "swarm-agent {}: cannot send its state for a checkpoint: {e}",
                self.id
            );
        }
        self.peers.at_step(self.step);
        let (peers, id, step) = (&mut self.peers, self.id, self.step);
        // The relay's positions are read where they lie (the world sent them before the tick,
        // so they are all there or never will be); the mesh's poses go through the table.
        let relayed = self.link.latest_positions(|all| {
            peers
                .positions_in(all, &tick.roster, id, step)
                .map(|seen| seen.len())
                .err()
        })?;
        let absent = match relayed {
            Some(absent) => absent,
            None => self.mesh_positions(&tick.roster)?,
        };
        let positions = match absent {
            None => Ok(self.peers.current()),
            Some(a) => Err(a),
        };
        match positions {
            Ok(heard) => {
                let at = self.state.pose.position();
                let seen = if self.perception.is_ideal() {
                    heard
                } else {
                    let poses = heard.positions().iter().zip(heard.headings());
                    let poses = poses.map(|(&p, &theta)| Pose::at(p, theta));
                    let peers = heard.ids().iter().copied().zip(poses);
                    self.perception
                        .perceive(self.step, at, peers, &mut self.perceived)
                };
                let peers = Peers::measure(at, seen, &mut self.distances);
                let law = match &self.law {
                    Some(law) => law.as_ref(),
                    None => self.params.law.get(),
                };
                let (p, k, me, rng) = (&self.params, self.step, &self.state, &mut self.rng);
                // A law of a user's may panic or give a command that is not finite: its robot
                // then leaves the swarm (the world quarantines its last pose), never the world.
                let out = match step_checked(p, law, self.id, k, me, peers, rng) {
                    Ok(out) => out,
                    Err(failure) => {
                        let name = law.name().to_owned();
                        return self.leave(&name, &failure);
                    }
                };
                self.metrics
                    .record(self.step, out.separation, out.next.command.behaviour, false);
                self.state = out.next;
                self.step += 1;
                let f = if out.sampled { flags::SAMPLED } else { 0 };
                let mut msg = self.pose_msg(f, out.separation);
                match self.fault {
                    Some(Fault::NanAt(s)) if s == self.step => msg.x = f64::NAN,
                    Some(Fault::WrongStepAt(s)) if s == self.step => msg.step += 7,
                    _ => {}
                }
                self.link.answer(&msg)?;
            }
            Err(reason) => {
                // Never step on a pose that is not for this step: tell the world instead.
                if !*fault_reported {
                    swarm_common::eline!("swarm-agent {}: {reason}", self.id);
                    *fault_reported = true;
                }
                let mut msg = self.pose_msg(flags::PEER_FAULT, None);
                msg.step = self.step + 1;
                self.link.answer(&msg)?;
            }
        }
        Ok(())
    }
}

/// The whole `swarm-agent` program: parse, run, map errors to exit codes.
pub fn main_entry() -> std::process::ExitCode {
    main_of("swarm-agent", std::env::args_os(), None)
}

/// The whole program of an agent that steers by `law`, named `program` in its messages: parse
/// `--swarm`, `--id` and `--domain` from the command line, join, run until the world stops the
/// run, and map errors to exit codes (0 stopped by the world, 1 a runtime failure, 2 bad
/// usage), as `swarm-agent` does.
pub fn main_with_law(
    program: &'static str,
    law: impl ControlLaw + 'static,
) -> std::process::ExitCode {
    let law: Arc<dyn ControlLaw> = Arc::new(law);
    main_of(program, std::env::args_os(), Some(&law))
}

/// The program on the arguments `args` (the program's name first).
fn main_of(
    program: &'static str,
    args: impl IntoIterator<Item = std::ffi::OsString>,
    law: Option<&Arc<dyn ControlLaw>>,
) -> std::process::ExitCode {
    let args: AgentArgs = match swarm_entry::parse_from(program, args) {
        Ok(a) => a,
        Err(code) => return code,
    };
    swarm_ipc::start(program);
    let me = format!("{program} {}", args.id);
    swarm_entry::finish(
        &me,
        run_robot(&args, None, law).map_err(|e| {
            let code = e.exit_code();
            (e, code)
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_11_the_wait_for_a_world_is_checked_not_defaulted() {
        assert_eq!(
            wait_from_env(None).unwrap(),
            Duration::from_secs_f64(DEFAULT_WAIT_S)
        );
        assert_eq!(
            wait_from_env(Some("2.5")).unwrap(),
            Duration::from_millis(2500)
        );
        for bad in ["1e20", "-1", "NaN", "inf", "soon", ""] {
            let err = wait_from_env(Some(bad)).unwrap_err();
            assert_eq!(err.exit_code(), 2, "{bad}");
            assert!(err.to_string().contains("SWARM_AGENT_WAIT_S"), "{err}");
        }
    }

    #[test]
    fn a_restart_does_not_take_its_predecessors_place_in_a_stale_tick() {
        use swarm_ipc::wire::Roster;
        let id = RobotId::new(3).unwrap();
        let tick = |tick| TickMsg {
            tick,
            roster: Roster::full(4),
            ..TickMsg::default()
        };
        // The restarted agent (step 0, never a member) reads the world's last tick, 63, which
        // still lists robot 3: it waits for its admission instead of "missing ticks".
        assert_eq!(place(&tick(63), id, false, 0), Place::Waiting);
        // Admitted at 66, it takes part from 66 on.
        assert_eq!(place(&tick(66), id, false, 66), Place::Member);
        assert_eq!(place(&tick(0), id, false, 0), Place::Member);
        let mut without = tick(70);
        without.roster.remove(id);
        assert_eq!(place(&without, id, true, 70), Place::Evicted);
        assert_eq!(place(&without, id, false, 0), Place::Waiting);
    }
}
