//! What the world makes of one pose it received during a tick (or the join): a verdict, decided
//! from the pose and what the world knows of its robot, and carried out by the lockstep. Kept
//! apart so that every rule has a test of its own.

use swarm_common::model::id::{IdVec, RobotId};
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::{PoseMsg, Roster};
use swarm_ipc::world::SenderId;

use super::faults;

/// What the world knows of the robots when it judges a pose.
pub(super) struct Known<'a> {
    pub(super) roster: &'a Roster,
    /// The publisher each robot's poses must come from, once bound.
    pub(super) senders: &'a IdVec<Option<SenderId>>,
    /// Each robot's latest recorded pose.
    pub(super) current: &'a IdVec<PoseMsg>,
    /// Whether the robots are joining: a robot's first pose binds its publisher, if the kernel
    /// says the process that sent it holds the robot's name.
    pub(super) joining: bool,
}

/// What to do with one pose.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Verdict {
    /// Not a robot of this run: ignored.
    Stranger,
    /// A robot out of the roster: perhaps a request to join.
    Outsider(RobotId),
    /// Not from the publisher bound to its robot (a forger, or a stale publisher): counted.
    Unbound,
    /// The robot's pose of the step before, sent again while the ticks paused: ignored.
    Repeated,
    /// The robot is gone, as its bridge reports: evicted as died, with this detail.
    Gone(RobotId, String),
    /// The robot could not step: a peer's pose was missing or wrong. The run cannot go on.
    PeerFault(RobotId),
    /// Implausible or for a wrong step: the robot is quarantined, for this reason.
    Quarantine(RobotId, String),
    /// Taken as the robot's pose for the step.
    Accept(RobotId),
}

/// A verdict, and the publisher to bind to the robot before it is carried out (a robot's first
/// pose at the join, whatever else is wrong with it).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Judged {
    pub(super) bind: Option<(RobotId, SenderId)>,
    pub(super) verdict: Verdict,
}

impl From<Verdict> for Judged {
    fn from(verdict: Verdict) -> Self {
        Self {
            bind: None,
            verdict,
        }
    }
}

/// The verdict on pose `s`, sent from publisher `from`, in the tick (or join) whose poses are
/// for `step`. `holder` says which process holds a robot's name (asked only at the join).
pub(super) fn judge(
    s: &PoseMsg,
    from: SenderId,
    step: u64,
    known: &Known<'_>,
    holder: impl FnOnce(RobotId) -> Option<u32>,
) -> Judged {
    let Some(id) = RobotId::new(s.id).filter(|&id| known.current.contains(id)) else {
        return Verdict::Stranger.into();
    };
    if !known.roster.contains(id) {
        return Verdict::Outsider(id).into();
    }
    // A pose counts only from the publisher bound to its robot: at the join, the one whose
    // process the kernel says holds the robot's name; later, that same publisher.
    let bind = match known.senders[id] {
        Some(b) if b == from => None,
        None if known.joining && s.step == step && holder(id) == Some(s.pid) => Some((id, from)),
        _ => return Verdict::Unbound.into(),
    };
    Judged {
        bind,
        verdict: on_bound(s, id, step, known),
    }
}

/// The verdict on a pose from the publisher bound to its robot `id`.
fn on_bound(s: &PoseMsg, id: RobotId, step: u64, known: &Known<'_>) -> Verdict {
    if s.step != step {
        // The step before is the robot's last pose sent again while the ticks paused; any
        // other step is a robot that lost count, and its `done` answers nothing.
        return if s.step + 1 == step {
            Verdict::Repeated
        } else {
            Verdict::Quarantine(
                id,
                format!("sent a pose for step {} in the tick to step {step}", s.step),
            )
        };
    }
    if s.flags & flags::GONE != 0 {
        // A bridge speaks for robots on another host; it watches their agents there.
        let detail = if s.flags & flags::HOST_LOST != 0 {
            format!(
                "lost with host '{}': its bridge or the connection to it is gone (reported by the bridge, process {}); unix_ms={:.1}",
                s.gone_host(),
                s.pid,
                faults::unix_ms()
            )
        } else {
            format!(
                "its agent on host '{}' is gone (reported by the bridge, process {}); unix_ms={:.1}",
                s.gone_host(),
                s.pid,
                faults::unix_ms()
            )
        };
        return Verdict::Gone(id, detail);
    }
    if s.flags & flags::PEER_FAULT != 0 {
        return Verdict::PeerFault(id);
    }
    if let Some(reason) = faults::implausible(s, &known.current[id]) {
        return Verdict::Quarantine(id, reason);
    }
    Verdict::Accept(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PID: u32 = 4242;

    fn id(i: u32) -> RobotId {
        RobotId::new(i).unwrap()
    }

    fn sender(raw: u128) -> SenderId {
        SenderId::new(raw)
    }

    /// Three robots at the origin, robot 3 out of the roster, robot 1 bound to publisher 1.
    struct World {
        roster: Roster,
        senders: IdVec<Option<SenderId>>,
        current: IdVec<PoseMsg>,
    }

    impl World {
        fn new() -> Self {
            let mut roster = Roster::full(3);
            roster.remove(id(3));
            let mut senders = IdVec::filled(3, None);
            senders[id(1)] = Some(sender(1));
            Self {
                roster,
                senders,
                current: IdVec::from_fn(3, |i| PoseMsg {
                    id: i.get(),
                    ..PoseMsg::default()
                }),
            }
        }

        fn known(&self, joining: bool) -> Known<'_> {
            Known {
                roster: &self.roster,
                senders: &self.senders,
                current: &self.current,
                joining,
            }
        }
    }

    fn pose(robot: u32, step: u64) -> PoseMsg {
        PoseMsg {
            id: robot,
            step,
            pid: PID,
            x: 0.1,
            ..PoseMsg::default()
        }
    }

    fn judged(w: &World, p: &PoseMsg, from: u128, joining: bool) -> Verdict {
        judge(p, sender(from), 5, &w.known(joining), |_| Some(PID)).verdict
    }

    #[test]
    fn a_bound_robot_s_pose_for_the_step_is_taken() {
        let w = World::new();
        let j = judge(&pose(1, 5), sender(1), 5, &w.known(false), |_| None);
        assert_eq!(j.verdict, Verdict::Accept(id(1)));
        assert_eq!(j.bind, None, "it is bound already");
    }

    #[test]
    fn only_the_bound_publisher_speaks_for_a_robot() {
        let w = World::new();
        assert_eq!(judged(&w, &pose(1, 5), 9, false), Verdict::Unbound);
        // Unbound robot 2: outside the join nobody can bind it.
        assert_eq!(judged(&w, &pose(2, 5), 2, false), Verdict::Unbound);
    }

    #[test]
    fn at_the_join_the_first_pose_of_the_names_holder_binds() {
        let w = World::new();
        let j = judge(&pose(2, 5), sender(2), 5, &w.known(true), |_| Some(PID));
        assert_eq!(j.verdict, Verdict::Accept(id(2)));
        assert_eq!(j.bind, Some((id(2), sender(2))));
        // Bound even when the pose itself is refused: it is the robot's publisher.
        let mut nan = pose(2, 5);
        nan.x = f64::NAN;
        let j = judge(&nan, sender(2), 5, &w.known(true), |_| Some(PID));
        assert!(matches!(j.verdict, Verdict::Quarantine(..)));
        assert_eq!(j.bind, Some((id(2), sender(2))));
        // A process that does not hold robot 2's name cannot bind it.
        let known = w.known(true);
        assert_eq!(
            judge(&pose(2, 5), sender(2), 5, &known, |_| Some(PID + 1)),
            Verdict::Unbound.into()
        );
        // Nor can a pose for another step.
        assert_eq!(judged(&w, &pose(2, 4), 2, true), Verdict::Unbound);
    }

    #[test]
    fn strangers_and_outsiders_are_told_apart() {
        let w = World::new();
        assert_eq!(judged(&w, &pose(0, 5), 1, false), Verdict::Stranger);
        assert_eq!(judged(&w, &pose(9, 5), 1, false), Verdict::Stranger);
        assert_eq!(judged(&w, &pose(3, 5), 3, false), Verdict::Outsider(id(3)));
    }

    #[test]
    fn the_step_before_is_a_repeat_and_any_other_step_is_quarantined() {
        let w = World::new();
        assert_eq!(judged(&w, &pose(1, 4), 1, false), Verdict::Repeated);
        let Verdict::Quarantine(who, why) = judged(&w, &pose(1, 12), 1, false) else {
            panic!("a pose for step 12 in the tick to 5 is not quarantined");
        };
        assert_eq!(who, id(1));
        assert!(why.contains("step 12 in the tick to step 5"), "{why}");
    }

    #[test]
    fn bridges_reports_and_peer_faults_and_implausible_poses() {
        let w = World::new();
        let mut gone = pose(1, 5);
        gone.flags = flags::GONE | flags::HOST_LOST;
        assert!(matches!(
            judged(&w, &gone, 1, false),
            Verdict::Gone(r, d) if r == id(1) && d.contains("lost with host")
        ));
        gone.flags = flags::GONE;
        assert!(matches!(
            judged(&w, &gone, 1, false),
            Verdict::Gone(_, d) if d.contains("its agent on host")
        ));
        let mut fault = pose(1, 5);
        fault.flags = flags::PEER_FAULT;
        assert_eq!(judged(&w, &fault, 1, false), Verdict::PeerFault(id(1)));
        let mut nan = pose(1, 5);
        nan.x = f64::NAN;
        assert!(matches!(
            judged(&w, &nan, 1, false),
            Verdict::Quarantine(_, d) if d.contains("non-finite")
        ));
    }
}
