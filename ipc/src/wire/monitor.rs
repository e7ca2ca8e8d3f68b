//! World ⇄ monitor: the world's status, and the monitor's control requests (pause, pace, stop).

use iceoryx2::prelude::ZeroCopySend;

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
