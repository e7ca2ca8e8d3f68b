//! World ⇄ monitor: the world's status, and the monitor's control requests (pause, pace, stop).

use iceoryx2::prelude::ZeroCopySend;
use swarm_common::run::event::{Event, EventKind};

wire_codes! {
    /// What the world is doing, as its status says.
    pub enum RunState("world state") {
        /// Waiting for its agents to join.
        Waiting = 0,
        /// Ticking.
        Running = 1,
        /// Paused by a monitor.
        Paused = 2,
        /// The run ended; the world is about to exit.
        Finished = 3,
        /// Published by a far host's bridge: the link to the world's host is down, and the
        /// bridge is reconnecting (the rest of the status is the last one that came through).
        LinkDown = 4,
    }
}

/// World → monitors, on every change and at most every 100 ms while running.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, bincode::Encode, bincode::Decode,
)]
pub struct StatusMsg {
    /// The world's session.
    pub session: u64,
    /// Ticks completed.
    pub tick: u64,
    /// A [`RunState`] code.
    pub state: u32,
    /// Robots of the run.
    pub robots: u32,
    /// Robots in the roster.
    pub alive: u32,
    /// Robots that joined so far (while waiting).
    pub joined: u32,
    /// Pace, ticks per second; 0 = as fast as possible.
    pub rate_hz: f64,
    /// Measured ticks per second over the last status period.
    pub ticks_per_s: f64,
    /// Integration step, seconds (real-time factor = `ticks_per_s · dt_s`).
    pub dt_s: f64,
}

wire_codes! {
    /// What a monitor asks of the world.
    pub enum Request("control request") {
        /// Stop ticking until resumed.
        Pause = 1,
        /// Resume ticking.
        Resume = 2,
        /// Pace to `rate_hz` ticks per second (0 = as fast as possible).
        SetRate = 3,
        /// End the run (the world stops its agents and exits).
        Stop = 4,
    }
}

/// Monitor → world.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, bincode::Encode, bincode::Decode,
)]
pub struct ControlMsg {
    /// The world session this request is for (requests for another are ignored).
    pub session: u64,
    /// A [`Request`] code.
    pub command: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// For [`Request::SetRate`].
    pub rate_hz: f64,
}

impl StatusMsg {
    /// What the world is doing, unless the code is unknown.
    pub fn run_state(&self) -> Result<RunState, super::UnknownCode> {
        RunState::try_from(self.state)
    }
}

impl ControlMsg {
    /// What is asked, unless the code is unknown.
    pub fn request(&self) -> Result<Request, super::UnknownCode> {
        Request::try_from(self.command)
    }
}

wire_codes! {
    /// What happened to a robot, as the world's event says (`swarm_common::run::event::EventKind`).
    pub enum EventCode("event kind") {
        /// It joined at the start of the run.
        Joined = 0,
        /// Its process exited.
        Died = 1,
        /// Its process lives but did not answer in time.
        Hung = 2,
        /// It left the roster.
        Evicted = 3,
        /// It came back.
        Rejoined = 4,
        /// It sent data that cannot be true, or its law failed.
        Quarantined = 5,
    }
}

impl From<EventKind> for EventCode {
    fn from(k: EventKind) -> Self {
        match k {
            EventKind::Joined => Self::Joined,
            EventKind::Died => Self::Died,
            EventKind::Hung => Self::Hung,
            EventKind::Evicted => Self::Evicted,
            EventKind::Rejoined => Self::Rejoined,
            EventKind::Quarantined => Self::Quarantined,
        }
    }
}

impl From<EventCode> for EventKind {
    fn from(c: EventCode) -> Self {
        match c {
            EventCode::Joined => Self::Joined,
            EventCode::Died => Self::Died,
            EventCode::Hung => Self::Hung,
            EventCode::Evicted => Self::Evicted,
            EventCode::Rejoined => Self::Rejoined,
            EventCode::Quarantined => Self::Quarantined,
        }
    }
}

/// Bytes of an event's detail on the wire; a longer detail is cut at a character boundary.
pub const EVENT_DETAIL: usize = 112;

/// World → monitors: one of the run's events (joins, deaths, hangs, evictions, rejoins,
/// quarantines), as it is logged, so that a live view tells a death from a hang.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct EventMsg {
    /// The world's session.
    pub session: u64,
    /// The tick it was seen at.
    pub tick: u64,
    /// The robot.
    pub id: u32,
    /// An [`EventCode`].
    pub kind: u32,
    /// Bytes of `detail` in use.
    pub detail_len: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The detail, UTF-8.
    pub detail: [u8; EVENT_DETAIL],
}

impl EventMsg {
    /// Event `e` of session `session`.
    pub fn new(session: u64, e: &Event) -> Self {
        let mut end = e.detail.len().min(EVENT_DETAIL);
        while !e.detail.is_char_boundary(end) {
            end -= 1;
        }
        let mut detail = [0u8; EVENT_DETAIL];
        detail[..end].copy_from_slice(&e.detail.as_bytes()[..end]);
        Self {
            session,
            tick: e.tick,
            id: e.id.get(),
            kind: EventCode::from(e.kind).code(),
            detail_len: u32::try_from(end).unwrap_or(0),
            reserved: 0,
            detail,
        }
    }

    /// What happened, unless the code is unknown.
    pub fn event_kind(&self) -> Result<EventKind, super::UnknownCode> {
        EventCode::try_from(self.kind).map(EventKind::from)
    }

    /// The detail, if it is UTF-8 within its bounds (a monitor is a guest: a bad one is left out).
    pub fn detail(&self) -> Option<&str> {
        let len = usize::try_from(self.detail_len).ok()?;
        std::str::from_utf8(self.detail.get(..len)?).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::model::id::RobotId;

    #[test]
    fn an_event_crosses_with_its_kind_and_its_detail_cut_at_a_character() {
        for kind in EventKind::ALL {
            let e = Event {
                tick: 7,
                id: RobotId::from_index(2),
                kind,
                detail: format!("{}é", "x".repeat(EVENT_DETAIL - 2)),
            };
            let m = EventMsg::new(5, &e);
            assert_eq!(m.event_kind(), Ok(kind));
            assert_eq!((m.session, m.tick, m.id), (5, 7, 3));
            // 110 x and a two-byte é fit; nothing is cut inside the é.
            assert_eq!(m.detail(), Some(e.detail.as_str()));
            let longer = Event {
                detail: format!("{}é", "x".repeat(EVENT_DETAIL - 1)),
                ..e
            };
            assert_eq!(
                EventMsg::new(5, &longer).detail(),
                Some("x".repeat(EVENT_DETAIL - 1).as_str())
            );
        }
        let mut bad = EventMsg::new(
            5,
            &Event {
                tick: 0,
                id: RobotId::FIRST,
                kind: EventKind::Died,
                detail: String::new(),
            },
        );
        bad.kind = 99;
        bad.detail_len = 10_000;
        assert!(bad.event_kind().is_err());
        assert_eq!(bad.detail(), None);
    }
}
