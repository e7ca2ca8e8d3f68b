//! Rejoin: an agent restarted with the id of an evicted robot asks to join (its first pose
//! carries `JOIN`); the world admits it at a tick boundary, telling it where it resumes (the
//! last pose recorded for it, with its BSRT counters), and takes it back into the roster once the
//! agent has published that pose, so its peers have it for the tick.

use std::time::{Duration, Instant};

use swarm_common::model::id::{IdVec, RobotId};
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::{AdmitMsg, PoseMsg, Roster};
use swarm_ipc::world::{SenderId, WorldPorts};

use super::members::Members;

/// How long an admitted agent has to confirm.
const CONFIRM_WITHIN: Duration = Duration::from_secs(2);

/// How often the world looks for the confirmation.
const CONFIRM_POLL: Duration = Duration::from_millis(2);

/// A robot's pending request to join.
#[derive(Clone, Copy, Debug)]
pub(super) struct Request {
    /// The step the world was at when it saw the request.
    seen: u64,
    /// When it saw it.
    pub(super) asked: Instant,
    /// The agent's process.
    pub(super) pid: u32,
}

/// Join requests of robots out of the roster.
pub(super) struct Admission {
    requests: IdVec<Option<Request>>,
}

impl Admission {
    /// No requests, for `robots` robots.
    pub(super) fn new(robots: usize) -> Self {
        Self {
            requests: IdVec::filled(robots, None),
        }
    }

    /// Notes `p` if it is a join request from a robot that is not in the roster.
    pub(super) fn note(&mut self, p: &PoseMsg, roster: &Roster, step: u64) {
        let Some(id) = RobotId::new(p.id) else { return };
        if p.flags & flags::JOIN == 0 || roster.contains(id) {
            return;
        }
        if let Some(slot @ None) = self.requests.get_mut(id) {
            *slot = Some(Request {
                seen: step,
                asked: Instant::now(),
                pid: p.pid,
            });
        }
    }

    /// Takes, at the boundary before tick `k`, every request old enough to admit: it must
    /// predate the whole previous tick, so that the peers' poses for `k` were sent after the
    /// newcomer subscribed. With nobody in the roster there are no peers to wait for. A request
    /// from a robot that has joined since (an agent repeats its request until it is a member) is
    /// dropped.
    pub(super) fn take_ready(&mut self, k: u64, roster: &Roster) -> Vec<(RobotId, Request)> {
        let roster_empty = roster.is_empty();
        self.requests
            .iter_mut()
            .filter_map(|(id, slot)| {
                if roster.contains(id) {
                    *slot = None;
                }
                slot.filter(|r| roster_empty || k >= r.seen + 2)?;
                slot.take().map(|r| (id, r))
            })
            .collect()
    }
}

/// Tells robot `id` it is admitted at tick `k` and waits for its confirmation: its resume pose
/// (flagged `ADMITTED`) and a `done`. Other join requests that arrive meanwhile are noted.
/// `None` if it did not confirm in time or a stop was requested.
pub(super) fn confirm(
    ports: &WorldPorts,
    members: &mut Members,
    admission: &mut Admission,
    (session, pid): (u64, u32),
    id: RobotId,
    k: u64,
) -> anyhow::Result<Option<(PoseMsg, SenderId)>> {
    members.forget_answer(id);
    ports.admit(&AdmitMsg {
        session,
        tick: k,
        id: id.get(),
        reserved: 0,
        resume: members.current()[id],
    })?;
    let deadline = Instant::now() + CONFIRM_WITHIN;
    let mut confirmed: Option<(PoseMsg, SenderId)> = None;
    loop {
        ports.drain_poses(|s, from| {
            if s.session != session {
                return;
            }
            // Only the process admitted (the kernel-verified holder of the robot's name)
            // confirms; its publisher is the one bound to the robot from now on.
            if s.id == id.get() && s.step == k && s.flags & flags::ADMITTED != 0 && s.pid == pid {
                confirmed = Some((*s, from));
            } else {
                admission.note(s, members.roster(), k);
            }
        })?;
        if confirmed.is_some() && members.signalled(id) {
            return Ok(confirmed);
        }
        if Instant::now() >= deadline || ports.stop_requested() {
            return Ok(None);
        }
        members.wait_signals(ports, CONFIRM_POLL)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn join(id: u32, pid: u32) -> PoseMsg {
        PoseMsg {
            id,
            pid,
            flags: flags::JOIN,
            ..PoseMsg::default()
        }
    }

    #[test]
    fn a_request_is_admitted_only_once_a_whole_tick_has_passed_and_only_from_outside() {
        let mut a = Admission::new(4);
        let mut roster = Roster::full(4);
        let three = RobotId::from_index(2);
        roster.remove(three);
        // A member's request, a pose without JOIN and an id beyond the run are not requests.
        a.note(&join(1, 10), &roster, 5);
        a.note(
            &PoseMsg {
                id: 3,
                ..PoseMsg::default()
            },
            &roster,
            5,
        );
        a.note(&join(9, 10), &roster, 5);
        assert!(a.take_ready(100, &roster).is_empty());
        a.note(&join(3, 33), &roster, 5);
        // The first request stands; a repeat does not move it later.
        a.note(&join(3, 34), &roster, 6);
        assert!(
            a.take_ready(6, &roster).is_empty(),
            "the tick after it was seen"
        );
        let ready = a.take_ready(7, &roster);
        assert_eq!(ready.len(), 1);
        assert_eq!((ready[0].0, ready[0].1.pid), (three, 33));
        assert!(a.take_ready(8, &roster).is_empty(), "taken once");
    }

    #[test]
    fn an_empty_roster_admits_at_once_and_a_member_drops_its_request() {
        let mut a = Admission::new(2);
        let mut roster = Roster::full(2);
        roster.remove(RobotId::from_index(0));
        roster.remove(RobotId::from_index(1));
        a.note(&join(1, 11), &roster, 5);
        assert_eq!(a.take_ready(5, &roster).len(), 1, "no peers to wait for");
        a.note(&join(2, 12), &roster, 5);
        roster.insert(RobotId::from_index(1));
        assert!(a.take_ready(9, &roster).is_empty(), "it joined meanwhile");
    }
}
