//! The agent's view of its peers: the latest pose of every robot, checked against the step it
//! must be for. Both topologies fill the same table, which keeps the topology behind one seam.

use swarm_common::model::geometry::Position;
use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::model::neighbours::{Gathered, Seen};
use swarm_common::model::state::Pose;
use swarm_ipc::wire::{Announcement, PeerPos, Roster};

/// What the table keeps of a peer's pose: the step, the pose and whether it may be used.
/// (A whole `PoseMsg` is 144 bytes; copying 256 of them per tick was a tenth of an agent's
/// time in a 256-robot relay.)
#[derive(Clone, Copy, Debug)]
struct Heard {
    step: u64,
    at: Pose,
    /// Neither flagged as a peer fault nor non-finite.
    valid: bool,
}

/// The two latest poses per robot id, by step parity: during tick `k` a fast peer may already
/// publish its pose for `k + 1` before a slow agent has read the one for `k`.
pub struct PeerTable {
    session: u64,
    /// Steps that can be true right now: the agent's own and the next.
    window: (u64, u64),
    latest: IdVec<[Option<Heard>; 2]>,
    /// The peers of the last step gathered.
    found: Gathered,
}

impl PeerTable {
    /// A table holding every robot's step-0 pose from the configuration: tick 0 needs no
    /// message, so no subscriber can miss it while connections form.
    pub fn new(a: &Announcement) -> Self {
        let robots = &a.config.robots;
        let latest = IdVec::from_fn(robots.len(), |id| {
            let p = &robots[id.index()];
            let at_start = Heard {
                step: 0,
                at: Pose {
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                },
                valid: true,
            };
            [Some(at_start), None]
        });
        Self {
            session: a.session,
            window: (0, 1),
            latest,
            found: Gathered::default(),
        }
    }

    /// Starts the table at `step` of a resumed run, with every robot where the checkpoint had
    /// it (`poses`, by id): the run's first tick needs no message, as tick 0 does not.
    pub fn start_at(&mut self, step: u64, poses: Vec<Pose>) {
        for ((_, slots), at) in self.latest.iter_mut().zip(poses) {
            let mut fresh = [None, None];
            fresh[parity(step)] = Some(Heard {
                step,
                at,
                valid: true,
            });
            *slots = fresh;
        }
        self.at_step(step);
    }

    /// Sets the agent's own step: only poses for it and the next are taken from now on. A pose
    /// labelled with any other step cannot come from an honest peer, and taking it would push
    /// out the one this step needs.
    pub fn at_step(&mut self, step: u64) {
        self.window = (step, step + 1);
    }

    /// Takes one received pose; others' sessions, unknown ids and steps outside the window are
    /// ignored.
    pub fn offer(&mut self, msg: &PeerPos) {
        if msg.session != self.session || msg.step < self.window.0 || msg.step > self.window.1 {
            return;
        }
        let Some(slots) = RobotId::new(msg.id).and_then(|id| self.latest.get_mut(id)) else {
            return;
        };
        let slot = &mut slots[parity(msg.step)];
        if slot.is_none_or(|h| msg.step >= h.step) {
            *slot = Some(Heard {
                step: msg.step,
                at: Pose {
                    x: msg.x,
                    y: msg.y,
                    theta: msg.theta,
                },
                valid: msg.usable == 1,
            });
        }
    }

    /// The poses at `step` of every roster member but `me`, in id order, or why not.
    pub fn positions(
        &mut self,
        roster: &Roster,
        me: RobotId,
        step: u64,
    ) -> Result<Seen<'_>, Absent> {
        self.gather(roster, me, step, |t, id| {
            let slots = t.latest.get(id).ok_or(Missing::NotInRun)?;
            let Some(p) = slots[parity(step)].filter(|h| h.step == step) else {
                let newest = slots.iter().flatten().map(|s| s.step).max();
                return Err(newest.map_or(Missing::NoneReceived, Missing::Latest));
            };
            if p.valid {
                Ok(p.at)
            } else {
                Err(Missing::NotValid)
            }
        })
    }

    /// [`Self::positions`] read straight from the relay's positions of every robot (indexed by
    /// id), without going through the table: at 256 robots the copy in and out of it was a
    /// sixth of an agent's time. The table keeps what it had (the start, at step 0).
    pub fn positions_in(
        &mut self,
        all: &[PeerPos],
        roster: &Roster,
        me: RobotId,
        step: u64,
    ) -> Result<Seen<'_>, Absent> {
        // The common case in one plain pass: every member's entry is there and right. Only
        // when one is not does the careful pass below find which and why.
        let mut out = std::mem::take(&mut self.found);
        out.clear();
        let (session, mine, robots) = (self.session, me.index(), self.latest.len());
        let whole = roster.each_index(|i| {
            if i == mine {
                return true;
            }
            match all.get(i) {
                Some(p)
                    if i < robots
                        && p.step == step
                        && p.session == session
                        && p.usable == 1
                        && p.id as usize == i + 1 =>
                {
                    out.push(RobotId::from_index(i), Position::new(p.x, p.y), p.theta);
                    true
                }
                _ => false,
            }
        });
        self.found = out;
        if whole {
            return Ok(self.found.seen());
        }
        self.gather(roster, me, step, |t, id| {
            t.latest.get(id).ok_or(Missing::NotInRun)?;
            let p = all
                .get(id.index())
                .filter(|p| p.id == id.get() && p.session == t.session)
                .ok_or(Missing::NoneReceived)?;
            if p.step != step {
                Err(Missing::Latest(p.step))
            } else if p.usable != 1 {
                Err(Missing::NotValid)
            } else {
                Ok(Pose {
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                })
            }
        })
    }

    /// The positions `find` gives for every roster member but `me`, or the first reason why
    /// one is not there.
    fn gather(
        &mut self,
        roster: &Roster,
        me: RobotId,
        step: u64,
        find: impl Fn(&Self, RobotId) -> Result<Pose, Missing>,
    ) -> Result<Seen<'_>, Absent> {
        let mut out = std::mem::take(&mut self.found);
        out.clear();
        let found = roster.ids().filter(|&j| j != me).try_for_each(|id| {
            let at = find(self, id).map_err(|m| Absent {
                in_flight: m.may_arrive(step),
                message: m.explain(id, step),
            })?;
            out.push(id, at.position(), at.theta);
            Ok(())
        });
        self.found = out;
        found.map(|()| self.found.seen())
    }

    /// The peers the last successful [`Self::positions`] or [`Self::positions_in`] found.
    pub fn current(&self) -> Seen<'_> {
        self.found.seen()
    }
}

/// Why the positions of a step are not all there.
#[derive(Debug)]
pub struct Absent {
    message: String,
    /// The missing pose may still be on its way: none has come yet, or only an older one. A
    /// peer answers the world before its send has reached every peer, and the world may start
    /// the next tick on a `done` forged in its name; its pose then arrives a moment later.
    pub in_flight: bool,
}

impl std::fmt::Display for Absent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Why a peer's position for a step is not there.
enum Missing {
    NotInRun,
    NoneReceived,
    Latest(u64),
    NotValid,
}

impl Missing {
    fn may_arrive(&self, step: u64) -> bool {
        match self {
            Self::NoneReceived => true,
            Self::Latest(n) => *n < step,
            Self::NotInRun | Self::NotValid => false,
        }
    }

    fn explain(self, id: RobotId, step: u64) -> String {
        match self {
            Self::NotInRun => format!("robot {id} in the roster is not in this run"),
            Self::NoneReceived => {
                format!("pose of robot {id} for step {step} is missing (none received)")
            }
            Self::Latest(n) => {
                format!("pose of robot {id} for step {step} is missing (latest is for step {n})")
            }
            Self::NotValid => format!("pose of robot {id} for step {step} is not valid"),
        }
    }
}

fn parity(step: u64) -> usize {
    usize::from(step % 2 == 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::run::preset;
    use swarm_ipc::wire::{PoseMsg, Topology};

    /// Offers a whole pose, as the relay's positions or the mesh carry it.
    fn offer(t: &mut PeerTable, m: PoseMsg) {
        t.offer(&PeerPos::from(&m));
    }

    /// Offers a finite pose of robot `id` at `step`.
    fn heard(t: &mut PeerTable, session: u64, id: u32, step: u64) {
        offer(
            t,
            PoseMsg {
                session,
                id,
                step,
                ..PoseMsg::default()
            },
        );
    }

    fn table() -> PeerTable {
        let config = preset::by_name("flock-2d").unwrap();
        PeerTable::new(&Announcement {
            session: 9,
            replay: false,
            world_pid: 1,
            topology: Topology::Mesh,
            bounded: true,
            config,
            resume: None,
            checkpoint_every: 0,
        })
    }

    #[test]
    fn the_relays_positions_are_read_in_place_and_checked_like_poses() {
        let mut t = table();
        let at = |id: u32, step: u64, usable: u8| PeerPos {
            session: 9,
            step,
            x: f64::from(id),
            y: -f64::from(id),
            theta: f64::from(id) / 10.0,
            id,
            usable,
            reserved: [0; 3],
        };
        let me = RobotId::FIRST;
        let all = [at(1, 4, 1), at(2, 4, 1), at(3, 4, 1), at(4, 4, 1)];
        let got = t.positions_in(&all, &Roster::full(4), me, 4).unwrap();
        assert_eq!(
            got.positions(),
            &[2.0, 3.0, 4.0].map(|v| Position::new(v, -v))
        );
        assert_eq!(got.headings(), &[0.2, 0.3, 0.4]);
        assert_eq!(got.ids(), &[2, 3, 4].map(|i| RobotId::new(i).unwrap()));
        let stale = [at(1, 4, 1), at(2, 4, 1), at(3, 3, 1), at(4, 4, 1)];
        let e = t.positions_in(&stale, &Roster::full(4), me, 4).unwrap_err();
        assert_eq!(
            e.to_string(),
            "pose of robot 3 for step 4 is missing (latest is for step 3)"
        );
        assert!(
            e.in_flight,
            "an older pose: the right one may be on its way"
        );
        let faulty = [at(1, 4, 1), at(2, 4, 0), at(3, 4, 1), at(4, 4, 1)];
        let e = t
            .positions_in(&faulty, &Roster::full(4), me, 4)
            .unwrap_err();
        assert_eq!(e.to_string(), "pose of robot 2 for step 4 is not valid");
        assert!(!e.in_flight);
        let e = t
            .positions_in(&all[..2], &Roster::full(4), me, 4)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "pose of robot 3 for step 4 is missing (none received)"
        );
        assert!(e.in_flight);
        // Out of the roster, out of the positions.
        let mut roster = Roster::full(4);
        roster.remove(RobotId::from_index(2));
        assert_eq!(t.positions_in(&stale, &roster, me, 4).unwrap().len(), 2);
    }

    #[test]
    fn step_zero_comes_from_the_configuration() {
        let mut t = table();
        let p = t.positions(&Roster::full(4), RobotId::FIRST, 0).unwrap();
        let want = [(10.0, 0.0), (0.0, -10.0), (-10.0, 0.0)].map(|(x, y)| Position::new(x, y));
        assert_eq!(p.positions(), &want);
    }

    #[test]
    fn a_pose_for_the_wrong_step_is_detected_not_used() {
        let mut t = table();
        heard(&mut t, 9, 2, 1);
        heard(&mut t, 9, 3, 1);
        let err = t
            .positions(&Roster::full(4), RobotId::FIRST, 1)
            .unwrap_err();
        let err = err.to_string();
        assert!(err.contains("robot 4") && err.contains("missing"), "{err}");
        heard(&mut t, 8, 4, 1);
        assert!(
            t.positions(&Roster::full(4), RobotId::FIRST, 1).is_err(),
            "another session's pose was used"
        );
        heard(&mut t, 9, 4, 1);
        assert!(t.positions(&Roster::full(4), RobotId::FIRST, 1).is_ok());
    }

    #[test]
    fn a_peer_one_step_ahead_does_not_hide_its_pose_for_this_step() {
        let mut t = table();
        heard(&mut t, 9, 2, 1);
        assert!(t.positions(&Roster::full(4), RobotId::FIRST, 0).is_ok());
        // Two steps ahead is outside the window at step 0: ignored, so step 0 stays usable.
        heard(&mut t, 9, 2, 2);
        assert!(t.positions(&Roster::full(4), RobotId::FIRST, 0).is_ok());
    }

    #[test]
    fn a_pose_labelled_with_a_far_step_cannot_push_out_the_real_one() {
        let mut t = table();
        t.at_step(5);
        for id in 2..=4 {
            heard(&mut t, 9, id, 5);
        }
        heard(&mut t, 9, 2, 11);
        assert!(t.positions(&Roster::full(4), RobotId::FIRST, 5).is_ok());
    }

    #[test]
    fn non_finite_poses_are_refused() {
        let mut t = table();
        offer(
            &mut t,
            PoseMsg {
                session: 9,
                id: 2,
                step: 0,
                x: f64::NAN,
                ..PoseMsg::default()
            },
        );
        assert!(
            t.positions(&Roster::full(4), RobotId::FIRST, 0)
                .unwrap_err()
                .to_string()
                .contains("not valid")
        );
    }
}
