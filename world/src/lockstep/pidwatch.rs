//! A process descriptor per robot (Linux `pidfd`): it becomes readable the moment the process
//! exits, so the world can sleep between ticks and still hear a death at once, without reading
//! `/proc` in a loop (which costs CPU in an idle swarm).

use std::os::fd::OwnedFd;
use std::time::Duration;

use swarm_common::model::id::{IdVec, RobotId};
use swarm_ipc::wire::Roster;

/// Robots' process descriptors.
pub(super) struct PidWatch {
    fds: IdVec<Option<OwnedFd>>,
}

impl PidWatch {
    pub(super) fn new(robots: usize) -> Self {
        Self {
            fds: IdVec::from_fn(robots, |_| None),
        }
    }

    /// Watches robot `id`'s process (if the kernel has pidfds; else the `/proc` poll covers it).
    pub(super) fn watch(&mut self, id: RobotId, pid: u32) {
        let fd = i32::try_from(pid)
            .ok()
            .and_then(rustix::process::Pid::from_raw)
            .and_then(|p| {
                rustix::process::pidfd_open(p, rustix::process::PidfdFlags::empty()).ok()
            });
        if let Some(slot) = self.fds.get_mut(id) {
            *slot = fd;
        }
    }

    /// Stops watching robot `id`.
    pub(super) fn forget(&mut self, id: RobotId) {
        if let Some(slot) = self.fds.get_mut(id) {
            *slot = None;
        }
    }

    /// Whether every robot of `roster` has a descriptor (else the world polls `/proc`).
    pub(super) fn complete(&self, roster: &Roster) -> bool {
        roster
            .ids()
            .all(|id| self.fds.get(id).is_some_and(Option::is_some))
    }

    /// Sleeps up to `timeout`, waking the moment a watched process exits; true if one did.
    pub(super) fn sleep(&self, timeout: Duration) -> bool {
        let mut polls: Vec<rustix::event::PollFd<'_>> = self
            .fds
            .values()
            .iter()
            .flatten()
            .map(|fd| rustix::event::PollFd::new(fd, rustix::event::PollFlags::IN))
            .collect();
        let t = rustix::event::Timespec {
            tv_sec: i64::try_from(timeout.as_secs()).unwrap_or(i64::MAX),
            tv_nsec: i64::from(timeout.subsec_nanos()),
        };
        // An error is a signal interrupting the sleep: the caller's loop checks what it must.
        rustix::event::poll(&mut polls, Some(&t)).is_ok_and(|n| n > 0)
    }
}
