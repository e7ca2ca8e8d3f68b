//! Rejoin: an agent restarted with the id of an evicted robot asks to join (its first pose
//! carries `JOIN`); the world admits it at a tick boundary, telling it where it resumes (the
//! last pose recorded for it, with its BSRT counters), and takes it back into the roster once the
//! agent has published that pose, so its peers have it for the tick.

use std::time::{Duration, Instant};

use swarm_common::wire::agent_to_world::flags;
use swarm_common::wire::{AdmitMsg, PoseMsg};

use super::{DONE_IN, Lockstep, faults};
use crate::summary::Event;

/// How long an admitted agent has to confirm.
const CONFIRM_WITHIN: Duration = Duration::from_secs(2);

impl Lockstep<'_> {
    /// Notes a join request from a robot that is not in the roster.
    pub(super) fn note_request(&mut self, p: &PoseMsg) {
        let id = p.id as usize;
        if p.flags & flags::JOIN != 0
            && id < self.requests.len()
            && !self.roster.contains(p.id)
            && self.requests[id].is_none()
        {
            self.requests[id] = Some((self.step, Instant::now(), p.pid));
        }
    }

    /// Admits, at the boundary before tick `k`, every robot whose request is old enough: the
    /// request must predate the whole previous tick, so that the peers' poses for `k` were sent
    /// after the newcomer subscribed. With nobody in the roster there are no peers to wait for.
    pub(super) fn admit_pending(&mut self, k: u64) -> anyhow::Result<()> {
        let empty = self.roster.is_empty();
        let ready: Vec<usize> = (1..self.requests.len())
            .filter(|&id| self.requests[id].is_some_and(|(seen, _, _)| empty || k >= seen + 2))
            .collect();
        for id in ready {
            let Some((_, asked, pid)) = self.requests[id].take() else {
                continue;
            };
            if !faults::process_alive(pid) {
                continue;
            }
            self.admit(k, id, asked)?;
        }
        Ok(())
    }

    fn admit(&mut self, k: u64, id: usize, asked: Instant) -> anyhow::Result<()> {
        let robot = u32::try_from(id).expect("id fits u32");
        let resume = self.current[id];
        self.answered[id] = 0;
        self.link.admit(&AdmitMsg {
            session: self.session,
            tick: k,
            id: robot,
            reserved: 0,
            resume,
        })?;
        let deadline = Instant::now() + CONFIRM_WITHIN;
        let mut confirmed: Option<PoseMsg> = None;
        loop {
            while let Some(s) = self
                .link
                .poses_in
                .receive()
                .map_err(super::ipc("cannot receive poses"))?
            {
                if s.session != self.session {
                    continue;
                }
                if s.id == robot && s.step == k && s.flags & flags::ADMITTED != 0 {
                    confirmed = Some(*s);
                } else if !self.roster.contains(s.id) {
                    self.note_request(&s);
                }
            }
            if confirmed.is_some() && self.answered[id] & DONE_IN != 0 {
                break;
            }
            if Instant::now() >= deadline || self.link.termination_requested() {
                return Ok(());
            }
            self.wait_signals(faults::LIVENESS_POLL)?;
        }
        let p = confirmed.expect("confirmed above");
        self.roster.insert(robot);
        self.current[id] = p;
        self.pids[id] = p.pid;
        self.pidfds.watch(robot, p.pid);
        let detail = format!(
            "process {}, resumed at ({:.3}, {:.3}) from step {}, {:.1} ms after its request; unix_ms={:.1}",
            p.pid,
            p.x,
            p.y,
            resume.step,
            asked.elapsed().as_secs_f64() * 1e3,
            faults::unix_ms()
        );
        eprintln!(
            "swarm-world: '{}' tick {k}: robot {id} rejoined ({detail})",
            self.opts.swarm
        );
        self.events.push(Event {
            tick: k,
            id: robot,
            kind: "rejoined".into(),
            detail,
        });
        if self.link.snapshot_out.is_some() {
            self.link.snapshot(&self.current[1..])?;
        }
        Ok(())
    }

    /// With nobody in the roster there is nothing to tick: wait for join requests instead.
    pub(super) fn wait_for_rejoins(&mut self) -> anyhow::Result<()> {
        self.wait_signals(faults::LIVENESS_POLL)?;
        while let Some(s) = self
            .link
            .poses_in
            .receive()
            .map_err(super::ipc("cannot receive poses"))?
        {
            if s.session == self.session {
                self.note_request(&s);
            }
        }
        self.admit_pending(self.step)
    }
}
