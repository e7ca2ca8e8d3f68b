//! Checkpoints of a multi-process run. The world keeps what it knows (tick, roster, every
//! robot's last recorded pose, events, metrics, digest); each robot's own state (its random
//! streams, its perception's memory, its driven velocity) lives in its agent, which sends it when
//! a tick says `Save`. The world checks each state against what it recorded for the robot, and
//! writes the checkpoint once it holds the state of every robot in the roster. A resumed world
//! hands the states out again, so a run goes on to the same bits even when its agents died with
//! their world.

use serde::{Deserialize, Serialize};
use swarm_common::model::id::RobotId;
use swarm_common::run::config::Config;
use swarm_common::run::event::Event;
use swarm_common::run::observer::Observer;
use swarm_common::run::resume::RobotCheckpoint;
use swarm_ipc::wire::{PoseMsg, Roster};

use super::flocking::FlockingThread;

/// Largest world checkpoint decoded (a record's frame is smaller still).
const MAX_BYTES: usize = 64 << 20;

/// Everything a multi-process run needs to go on from a step.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct WorldCheckpoint {
    /// The session of the world that took it.
    pub(crate) session: u64,
    /// The step it was taken at: the next tick is this one.
    pub(crate) step: u64,
    /// The metrics and the digest so far (bincode writes them as the two fields they were).
    pub(crate) observer: Observer,
    /// Who was in the roster.
    pub(crate) roster: Vec<RobotId>,
    /// Every robot's last recorded pose, by id (its process is the old world's business:
    /// the pid is cleared when the run resumes).
    pub(crate) held: Vec<PoseMsg>,
    pub(crate) events: Vec<Event>,
    pub(crate) ignored_poses: u64,
    pub(crate) ignored_signals: u64,
    /// The pace the run had (a monitor may have changed it).
    pub(crate) rate_hz: Option<f64>,
    /// Each robot's state as its agent sent it ([`RobotCheckpoint`], encoded), by id; `None`
    /// for a robot out of the roster.
    pub(crate) robots: Vec<Option<Vec<u8>>>,
}

impl WorldCheckpoint {
    pub(crate) fn encode(&self) -> Vec<u8> {
        swarm_common::run::record::encode_state(self)
    }

    /// The checkpoint in `bytes`, if it is one of a run of `cfg` (bounded as a record's reader
    /// is: a forged length allocates nothing).
    pub(crate) fn decode(bytes: &[u8], cfg: &Config) -> Result<Self, String> {
        let (cp, _): (Self, usize) =
            swarm_common::run::record::decode_state::<Self, MAX_BYTES>(bytes, "the checkpoint")?;
        let n = cfg.robots.len();
        let fits = cp.step <= cfg.steps
            && cp.held.len() == n
            && cp.robots.len() == n
            && cp.observer.metrics().robot_count() == n
            && cp.roster.iter().all(|id| id.index() < n)
            && RobotId::all(n).all(|id| cp.roster.contains(&id) == cp.robots[id.index()].is_some());
        if !fits {
            return Err(format!(
                "the checkpoint of step {} is not one of a run of this configuration",
                cp.step
            ));
        }
        for (i, state) in cp.robots.iter().enumerate() {
            if let Some(bytes) = state {
                let robot = RobotCheckpoint::decode(bytes)?;
                let id = RobotId::from_index(i);
                if robot.id != id || robot.step != cp.step || robot.session != cp.session {
                    return Err(format!(
                        "the checkpoint of step {} holds a state of robot {} at step {} as robot {id}'s",
                        cp.step, robot.id, robot.step
                    ));
                }
            }
        }
        Ok(cp)
    }

    /// The same checkpoint, as if `session` had taken it (a resumed run's copy of the one it goes
    /// on from).
    pub(crate) fn for_session(&self, session: u64) -> Self {
        let mut cp = self.clone();
        cp.session = session;
        for state in cp.robots.iter_mut().flatten() {
            if let Ok(mut robot) = RobotCheckpoint::decode(state) {
                robot.session = session;
                *state = robot.encode();
            }
        }
        cp
    }

    /// Every robot's position at the checkpoint, by id.
    pub(crate) fn poses(&self) -> Vec<swarm_common::model::state::Pose> {
        self.held.iter().map(|h| h.state().pose).collect()
    }

    pub(crate) fn roster(&self) -> Roster {
        let mut r = Roster::default();
        for &id in &self.roster {
            r.insert(id);
        }
        r
    }
}

/// A checkpoint under way: the world's part taken before the tick that said `Save`, the robots'
/// states as they come.
pub(crate) struct Pending {
    world: WorldCheckpoint,
    /// A robot whose state came twice, differently (someone else sent one in its name): the
    /// checkpoint is not written, rather than written with a state that may be forged.
    conflicts: Vec<RobotId>,
}

impl Pending {
    /// A checkpoint whose world part is `world` (its robots' states still to come).
    pub(crate) fn new(world: WorldCheckpoint) -> Self {
        Self {
            world,
            conflicts: Vec::new(),
        }
    }

    /// Takes one state an agent sent, if it is a state of a roster robot at this checkpoint's
    /// step, in this run, at the pose the world recorded for it.
    pub(crate) fn offer(&mut self, bytes: &[u8]) {
        let Ok(robot) = RobotCheckpoint::decode(bytes) else {
            return;
        };
        let w = &mut self.world;
        let i = robot.id.index();
        let pose = robot.state.pose;
        let fits = robot.session == w.session
            && robot.step == w.step
            && w.roster.contains(&robot.id)
            && w.held.get(i).is_some_and(|h| h.same_place(&pose));
        if !fits {
            return;
        }
        match &w.robots[i] {
            Some(had) if had.as_slice() != bytes => self.conflicts.push(robot.id),
            Some(_) => {}
            None => w.robots[i] = Some(bytes.to_vec()),
        }
    }

    /// The checkpoint, once every roster robot's state is in; else why not.
    pub(crate) fn finish(self) -> Result<WorldCheckpoint, String> {
        if !self.conflicts.is_empty() {
            return Err(format!(
                "two different states came for robot {}",
                self.conflicts[0]
            ));
        }
        let missing: Vec<String> = self
            .world
            .roster
            .iter()
            .filter(|id| self.world.robots[id.index()].is_none())
            .map(ToString::to_string)
            .collect();
        if missing.is_empty() {
            Ok(self.world)
        } else {
            Err(format!(
                "no state came from robot{} {}",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", ")
            ))
        }
    }
}

impl super::Lockstep<'_> {
    /// Whether tick `k` takes a checkpoint: every `checkpoint_every` ticks of a recorded run,
    /// never at its start (the configuration is the start) nor at or past its configured end
    /// (a live run goes on past it, and a resumed run ends there).
    pub(super) fn checkpoints_at(&self, k: u64) -> bool {
        let every = self.opts.checkpoint_every;
        self.recorder.is_some()
            && every > 0
            && k > 0
            && k.is_multiple_of(every)
            && k < self.cfg.steps
    }

    /// The world's part of a checkpoint at the current step, before the tick that says `Save`.
    pub(super) fn begin_checkpoint(&mut self) {
        let mut observer = self.observer.clone();
        if let Some(track) = self.flocking.as_ref().and_then(FlockingThread::snapshot) {
            observer.put_flocking(track);
        }
        let current = self.members.current();
        self.pending = Some(Pending::new(WorldCheckpoint {
            session: self.session,
            step: self.step,
            observer,
            roster: self.members.roster().ids().collect(),
            held: current.values().to_vec(),
            events: self.faults.events.clone(),
            ignored_poses: self.ignored_poses,
            ignored_signals: self.ignored_signals,
            rate_hz: self.pace.rate_hz(),
            robots: vec![None; current.len()],
        }));
    }

    /// After the tick that said `Save`: every agent that answered it sent its state before its
    /// pose, so the states are in; the checkpoint is written if they all are.
    pub(super) fn end_checkpoint(&mut self) -> anyhow::Result<()> {
        let Some(mut pending) = self.pending.take() else {
            return Ok(());
        };
        self.ports.drain_states(|bytes| pending.offer(bytes))?;
        let step = pending.world.step;
        let outcome = match (pending.finish(), &mut self.recorder) {
            (Ok(cp), Some(r)) => {
                if r.checkpoint(step, cp.encode())? {
                    Ok(())
                } else {
                    Err(format!(
                        "it is larger than a record's frame ({} MiB)",
                        swarm_common::run::record::MAX_FRAME >> 20
                    ))
                }
            }
            (Ok(_), None) => Ok(()),
            (Err(why), _) => Err(why),
        };
        if let Err(why) = outcome {
            // Said the first few times: a run whose far robots cannot send their states would
            // say it at every checkpoint.
            self.lost_checkpoints += 1;
            if self.lost_checkpoints <= 3 {
                swarm_common::eline!(
                    "swarm-world: '{}' step {step}: no checkpoint: {why}{}",
                    self.opts.swarm,
                    if self.lost_checkpoints == 3 {
                        " (no more is said of checkpoints not taken)"
                    } else {
                        ""
                    }
                );
            }
        }
        Ok(())
    }

    /// Takes the run up where `cp` left it: the robots of its roster join at its step.
    pub(super) fn restore(&mut self, cp: WorldCheckpoint) {
        let session = self.session;
        self.members.restore(&cp.roster(), |id, held| {
            *held = PoseMsg {
                session,
                pid: 0,
                ..cp.held[id.index()]
            };
        });
        self.step = cp.step;
        self.first_step = cp.step;
        self.observer = cp.observer;
        if let Some(fresh) = self.flocking.take() {
            drop(fresh.finish());
            self.flocking = self.observer.take_flocking().map(FlockingThread::start);
        }
        self.faults.events = cp.events;
        self.events_sent = self.faults.events.len();
        self.ignored_poses = cp.ignored_poses;
        self.ignored_signals = cp.ignored_signals;
        self.resumed = Some(Resumed {
            rate_hz: cp.rate_hz,
        });
    }
}

/// What a resumed run took from its checkpoint beyond the robots.
#[derive(Clone, Copy, Debug)]
pub(super) struct Resumed {
    /// The pace it had.
    pub(super) rate_hz: Option<f64>,
}
