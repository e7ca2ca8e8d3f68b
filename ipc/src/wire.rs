//! What crosses process boundaries between the world, the agents and the monitor: fixed-size
//! `#[repr(C)]` samples (iceoryx2 payload rules: `Copy`, no heap), grouped by direction, and the
//! service names, built in one place.
//! Robot ids travel as plain `u32`s (a sample is plain data) and become
//! [`swarm_common::model::id::RobotId`]s the moment they are read.

/// A closed set of codes carried as a `u32`: an enum with its wire code, read back with
/// `TryFrom<u32>`, which refuses a code nobody defined (from a newer peer, or a forged sample)
/// instead of mapping it to a default.
macro_rules! wire_codes {
    ($(#[$m:meta])* $vis:vis enum $name:ident ($what:literal) {
        $($(#[$vm:meta])* $var:ident = $code:literal,)+
    }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        $vis enum $name {
            $($(#[$vm])* $var,)+
        }

        impl $name {
            /// Its code on the wire.
            #[must_use]
            pub const fn code(self) -> u32 {
                match self {
                    $(Self::$var => $code,)+
                }
            }
        }

        impl TryFrom<u32> for $name {
            type Error = $crate::wire::UnknownCode;

            fn try_from(code: u32) -> Result<Self, Self::Error> {
                match code {
                    $($code => Ok(Self::$var),)+
                    code => Err($crate::wire::UnknownCode { what: $what, code }),
                }
            }
        }
    };
}

/// A wire code outside its closed set: the sample is refused (and counted where it arrives).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} code {code}")]
pub struct UnknownCode {
    /// Which set ("control request", "world state", "tick command").
    pub what: &'static str,
    /// The code received.
    pub code: u32,
}

pub mod agent_to_world;
pub mod monitor;
pub mod service_names;
pub mod world_to_agent;

pub use agent_to_world::{MAX_LAW_NAME, PoseMsg};
pub use monitor::{ControlMsg, EventMsg, Request, RunState, StatusMsg};
pub use world_to_agent::{
    AdmitMsg, Announcement, BindingMsg, Command, PeerPos, ResumeFrom, Roster, TickMsg, Topology,
};

/// Robot ids fit in the roster bit set and in the event ids of the `done` service.
pub const MAX_WIRE_ROBOTS: usize = swarm_common::run::config::MAX_PROCESS_ROBOTS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_wire_code_reads_back_and_an_unknown_one_is_refused() {
        for s in [
            RunState::Waiting,
            RunState::Running,
            RunState::Paused,
            RunState::Finished,
            RunState::LinkDown,
        ] {
            assert_eq!(RunState::try_from(s.code()), Ok(s));
        }
        for r in [
            Request::Pause,
            Request::Resume,
            Request::SetRate,
            Request::Stop,
        ] {
            assert_eq!(Request::try_from(r.code()), Ok(r));
        }
        for c in [Command::Step, Command::Stop] {
            assert_eq!(Command::try_from(c.code()), Ok(c));
        }
        let unknown = Request::try_from(0).unwrap_err();
        assert_eq!(unknown.code, 0);
        assert_eq!(unknown.to_string(), "unknown control request code 0");
        assert!(RunState::try_from(5).is_err());
        assert!(Command::try_from(u32::MAX).is_err());
        let tick = TickMsg {
            command: 9,
            ..TickMsg::default()
        };
        assert!(!tick.is_stop() && tick.order().is_err());
    }
}
