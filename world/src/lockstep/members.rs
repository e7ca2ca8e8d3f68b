//! The robots of a run as the world sees them: who is in the roster, every robot's latest pose,
//! the pose each sent for the tick under way, which of pose and `done` each has sent this tick,
//! and the process that speaks for each.

use std::time::Duration;

use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Config;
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
    roster: Roster,
    /// Each robot's latest recorded pose.
    current: IdVec<PoseMsg>,
    /// Each robot's pose for the step the tick under way leads to.
    next: IdVec<Option<PoseMsg>>,
    /// Each robot's agent process.
    pids: IdVec<u32>,
    /// The publisher each robot's poses must come from, once bound.
    senders: IdVec<Option<swarm_ipc::world::SenderId>>,
    answered: IdVec<u8>,
}

impl Members {
    /// Every robot of `cfg` in the roster, at its start pose.
    pub(super) fn new(cfg: &Config, session: u64) -> Self {
        let n = cfg.robots.len();
        Self {
            roster: Roster::full(n),
            current: IdVec::from_fn(n, |id| {
                let p = &cfg.robots[id.index()];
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

    /// Who takes part in the next tick.
    pub(super) fn roster(&self) -> &Roster {
        &self.roster
    }

    /// Each robot's latest recorded pose.
    pub(super) fn current(&self) -> &IdVec<PoseMsg> {
        &self.current
    }

    /// Robot `id`'s pose for the step the tick under way leads to, once it is in.
    pub(super) fn next(&self, id: RobotId) -> Option<PoseMsg> {
        self.next[id]
    }

    /// Each robot's agent process (0 before it joined).
    pub(super) fn pids(&self) -> &IdVec<u32> {
        &self.pids
    }

    /// The publisher each robot's poses must come from, once bound.
    pub(super) fn senders(&self) -> &IdVec<Option<swarm_ipc::world::SenderId>> {
        &self.senders
    }

    /// Binds robot `id`'s poses to the publisher `from`.
    pub(super) fn bind(&mut self, id: RobotId, from: swarm_ipc::world::SenderId) {
        self.senders[id] = Some(from);
    }

    /// Notes that robot `id` joined from process `pid`.
    pub(super) fn joined(&mut self, id: RobotId, pid: u32) {
        self.pids[id] = pid;
        self.current[id].pid = pid;
    }

    /// Takes robot `id` back into the roster at pose `p`, from its process `p.pid`.
    pub(super) fn rejoin(&mut self, id: RobotId, p: PoseMsg) {
        self.roster.insert(id);
        self.current[id] = p;
        self.pids[id] = p.pid;
    }

    /// Takes robot `id` out of the roster; whether it was in it.
    pub(super) fn evict(&mut self, id: RobotId) -> bool {
        let was = self.roster.contains(id);
        self.roster.remove(id);
        was
    }

    /// The roster and the poses of a checkpoint: `roster`, and each robot's pose as `place`
    /// sets it.
    pub(super) fn restore(
        &mut self,
        roster: &Roster,
        mut place: impl FnMut(RobotId, &mut PoseMsg),
    ) {
        self.roster = *roster;
        for (id, held) in self.current.iter_mut() {
            place(id, held);
        }
    }

    /// Moves every roster robot to its pose for the next step, and gives what each was and
    /// answered (`None` for a robot out of the roster, which neither moved nor decided).
    pub(super) fn advance(&mut self, mut each: impl FnMut(RobotId, Option<(PoseMsg, PoseMsg)>)) {
        for id in RobotId::all(self.current.len()) {
            let moved = self.next[id]
                .filter(|_| self.roster.contains(id))
                .map(|next| (std::mem::replace(&mut self.current[id], next), next));
            each(id, moved);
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

    /// Roster robots whose `done` is in but whose pose is not. An agent signals only after its
    /// pose is out, so such a `done` came early, or from someone else: it is not believed until
    /// the pose is in too (it is kept, not taken back: a `done` taken back while the pose was
    /// on its way was never given again, and left an honest robot looking silent).
    pub(super) fn unposed_dones(&self) -> usize {
        self.roster
            .ids()
            .filter(|&id| self.answered[id] == DONE_IN)
            .count()
    }

    /// Whether robot `id`'s pose for the tick is in.
    pub(super) fn posed(&self, id: RobotId) -> bool {
        self.answered[id] & POSE_IN != 0
    }

    /// Counts robot `id` as having signalled: it was seen asleep with its pose in, so its send
    /// (which comes before its `done`) is over.
    pub(super) fn mark_signalled(&mut self, id: RobotId) {
        self.answered[id] |= DONE_IN;
    }

    /// Roster robots that have sent both their pose and their `done`.
    pub(super) fn answered_in_roster(&self) -> usize {
        self.roster
            .ids()
            .filter(|&id| self.answered[id] == ANSWERED)
            .count()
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

    /// [`Self::silent`], for messages: at most ten ids (a robot that has signalled is not
    /// missing, even before its pose is taken).
    pub(super) fn silent_list(&self) -> String {
        id_list(self.silent())
    }

    /// Roster robots that signalled but whose pose is not in, as a short list.
    pub(super) fn unposed_list(&self) -> String {
        id_list(self.unanswered().filter(|&id| self.signalled(id)))
    }

    /// Blocks until agents signal `done` or `timeout` passes, and marks every robot that did
    /// (an admission waits for a newcomer's signal; only the roster counts toward the tick).
    pub(super) fn wait_signals(
        &mut self,
        ports: &WorldPorts,
        timeout: Duration,
    ) -> swarm_ipc::error::Result<()> {
        let answered = &mut self.answered;
        ports.wait_done(timeout, |id| {
            if let Some(a) = answered.get_mut(id) {
                *a |= DONE_IN;
            }
        })
    }
}

/// `ids` as a list of at most ten, then an ellipsis.
fn id_list(ids: impl Iterator<Item = RobotId>) -> String {
    let ids: Vec<String> = ids.map(|i| i.to_string()).collect();
    if ids.len() > 10 {
        format!("{}, …", ids[..10].join(", "))
    } else {
        ids.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_roster_robots_move_and_an_evicted_one_comes_back_where_it_rejoins() {
        let cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
        let mut m = Members::new(&cfg, 7);
        let (one, two) = (RobotId::from_index(0), RobotId::from_index(1));
        assert_eq!(m.roster().len(), 4);
        let at = |x: u32| PoseMsg {
            session: 7,
            x: f64::from(x),
            pid: 40 + x,
            ..PoseMsg::default()
        };
        m.begin_tick();
        m.accept(one, at(1));
        m.accept(two, at(2));
        assert!(m.posed(one) && !m.posed(RobotId::from_index(2)));
        assert!(m.evict(two) && !m.evict(two), "evicted once");
        let mut moved = Vec::new();
        m.advance(|id, was| moved.push((id, was.map(|(_, next)| next.x))));
        // Robot 2 sent a pose but is out: it neither moved nor decided; 3 and 4 sent none.
        assert_eq!(moved[0], (one, Some(1.0)));
        assert_eq!(moved[1], (two, None));
        assert_eq!(moved[2].1, None);
        assert_eq!(m.current()[one].x, 1.0);
        assert_eq!(m.current()[two].x, cfg.robots[1].x);
        m.rejoin(two, at(5));
        assert!(m.roster().contains(two));
        assert_eq!((m.current()[two].x, m.pids()[two]), (5.0, 45));
    }
}
