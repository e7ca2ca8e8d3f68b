//! World ⇄ monitor: the world's status, and the monitor's control requests (pause, pace, stop).

use iceoryx2::prelude::ZeroCopySend;

/// What the world is doing.
pub mod world_state {
    /// Waiting for its agents to join.
    pub const WAITING: u32 = 0;
    /// Ticking.
    pub const RUNNING: u32 = 1;
    /// Paused by a monitor.
    pub const PAUSED: u32 = 2;
    /// The run ended; the world is about to exit.
    pub const FINISHED: u32 = 3;
    /// Published by a far host's bridge: the link to the world's host is down, and the bridge
    /// is reconnecting (the rest of the status is the last one that came through).
    pub const LINK_DOWN: u32 = 4;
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
    /// One of [`world_state`].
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

/// What a monitor asks of the world.
pub mod control {
    /// Stop ticking until resumed.
    pub const PAUSE: u32 = 1;
    /// Resume ticking.
    pub const RESUME: u32 = 2;
    /// Pace to `rate_hz` ticks per second (0 = as fast as possible).
    pub const SET_RATE: u32 = 3;
    /// End the run (the world stops its agents and exits).
    pub const STOP: u32 = 4;
}

/// Monitor → world.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, bincode::Encode, bincode::Decode,
)]
pub struct ControlMsg {
    /// The world session this request is for (requests for another are ignored).
    pub session: u64,
    /// One of [`control`].
    pub command: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// For [`control::SET_RATE`].
    pub rate_hz: f64,
}
