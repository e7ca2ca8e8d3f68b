//! The robots of a run as the world sees them: who is in the roster, every robot's latest pose,
//! the pose each sent for the tick under way, which of pose and `done` each has sent this tick,
//! and the process that speaks for each.

use std::time::Duration;

use swarm_common::config::Config;
use swarm_common::id::{IdVec, RobotId};
use swarm_common::state::Behaviour;
use swarm_ipc::wire::{PoseMsg, Roster};
use swarm_ipc::world::WorldPorts;

/// The robot's pose for the tick arrived.
const POSE_IN: u8 = 1;
/// The robot's `done` for the tick arrived.
const DONE_IN: u8 = 2;
/// Both.
const ANSWERED: u8 = POSE_IN | DONE_IN;

/// Every robot of a run, in or out of the roster.
pub(super) struct Members {
    /// Who takes part in the next tick.
    pub(super) roster: Roster,
    /// Each robot's latest recorded pose.
    pub(super) current: IdVec<PoseMsg>,
    /// Each robot's pose for the step the tick under way leads to.
    pub(super) next: IdVec<Option<PoseMsg>>,
    /// Each robot's agent process.
    pub(super) pids: IdVec<u32>,
    /// The publisher each robot's poses must come from, once bound.
    pub(super) senders: IdVec<Option<swarm_ipc::world::SenderId>>,
    answered: IdVec<u8>,
}

impl Members {
    /// Every robot of `cfg` in the roster, at its start pose.
    pub(super) fn new(cfg: &Config, session: u64) -> Self {
        let n = cfg.robots.len();
        Self {
            roster: Roster::full(n),
            current: IdVec::from_fn(n, |id| {
                let p = cfg.robots[id.index()];
                PoseMsg {
                    session,
                    id: id.get(),
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                    // The original's placeholder state at step 0.
                    behaviour: Behaviour::Free as u8,
                    ..PoseMsg::default()
                }
            }),
            next: IdVec::filled(n, None),
            pids: IdVec::filled(n, 0),
            senders: IdVec::filled(n, None),
            answered: IdVec::filled(n, 0),
        }
    }

    /// Forgets the answers of the last tick.
    pub(super) fn begin_tick(&mut self) {
        self.answered.fill(0);
        self.next.fill(None);
    }

    /// Forgets what robot `id` answered (it is being admitted).
    pub(super) fn forget_answer(&mut self, id: RobotId) {
        self.answered[id] = 0;
    }

    /// Takes `p` as robot `id`'s pose for the tick.
    pub(super) fn accept(&mut self, id: RobotId, p: PoseMsg) {
        self.next[id] = Some(p);
        self.answered[id] |= POSE_IN;
    }

    /// Whether robot `id` signalled `done` this tick.
    pub(super) fn signalled(&self, id: RobotId) -> bool {
        self.answered[id] & DONE_IN != 0
    }

    /// Robots that signalled so far (while the run waits for its agents).
    pub(super) fn signalled_count(&self) -> usize {
        self.answered
            .values()
            .iter()
            .filter(|&&a| a & DONE_IN != 0)
            .count()
    }

    /// Takes back the `done` of every roster robot whose pose has not arrived, and returns how
    /// many. A `done` carries nothing but a robot's id, and an agent signals only after its pose
    /// is delivered, so a `done` ahead of its pose was sent by someone else: believing it would
    /// close the tick early and evict the robots that had not answered yet.
    pub(super) fn retract_unposed(&mut self) -> usize {
        let mut retracted = 0;
        for id in self.roster.ids() {
            let a = &mut self.answered[id];
            if *a == DONE_IN {
                *a = 0;
                retracted += 1;
            }
        }
        retracted
    }

    /// Roster robots that signalled `done` this tick.
    pub(super) fn signalled_in_roster(&self) -> usize {
        self.roster.ids().filter(|&id| self.signalled(id)).count()
    }

    /// Roster robots that have not sent both their pose and their `done`.
    pub(super) fn unanswered(&self) -> impl Iterator<Item = RobotId> + '_ {
        self.roster
            .ids()
            .filter(|&id| self.answered[id] != ANSWERED)
    }

    /// Roster robots that have not signalled `done`.
    pub(super) fn silent(&self) -> impl Iterator<Item = RobotId> + '_ {
        self.roster.ids().filter(|&id| !self.signalled(id))
    }

    /// [`Self::unanswered`], for messages: at most ten ids.
    pub(super) fn unanswered_list(&self) -> String {
        let ids: Vec<String> = self.unanswered().map(|i| i.to_string()).collect();
        if ids.len() > 10 {
            format!("{}, …", ids[..10].join(", "))
        } else {
            ids.join(", ")
        }
    }

    /// Blocks until agents signal `done` or `timeout` passes; returns how many roster robots
    /// signalled for the first time this tick. Everyone is marked (an admission waits for a
    /// newcomer's signal); only the roster counts toward the tick.
    pub(super) fn wait_signals(
        &mut self,
        ports: &WorldPorts,
        timeout: Duration,
    ) -> swarm_ipc::error::Result<usize> {
        let (answered, roster) = (&mut self.answered, &self.roster);
        let mut fresh = 0;
        ports.wait_done(timeout, |id| {
            if let Some(a) = answered.get_mut(id) {
                let new = *a & DONE_IN == 0;
                *a |= DONE_IN;
                if new && roster.contains(id) {
                    fresh += 1;
                }
            }
        })?;
        Ok(fresh)
    }
}
