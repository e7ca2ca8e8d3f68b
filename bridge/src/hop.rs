//! What crosses between the bridges: batches of messages, bincode-encoded, one zenoh sample per
//! batch. Down is the world's host to the far hosts (the run, ticks with their snapshot,
//! admissions, status); up is a far host to the world's host (poses, `done`s, checkpoint states,
//! deaths, control).
//! One publisher per direction over one TCP link keeps each direction in order, which is what
//! the lockstep needs: a robot's pose is published on the world's host before its `done`.

use bincode::{Decode, Encode};
use swarm_ipc::wire::{AdmitMsg, ControlMsg, PoseMsg, StatusMsg, TickMsg};

/// The version of this protocol: bridges of another version refuse each other.
pub const PROTOCOL: u32 = 3;

/// The largest batch a bridge decodes (a tick of the largest swarm with its snapshot fits many
/// times over).
const MAX_BATCH: usize = 64 << 20;

/// Far host → world's host.
#[derive(Clone, Debug, PartialEq, Encode, Decode)]
pub enum Up {
    /// A far bridge introduces itself and the robots whose agents run on its host.
    Hello {
        /// [`PROTOCOL`] of the far bridge.
        protocol: u32,
        /// Its host's name.
        host: String,
        /// Its robots, `first..=last`.
        first: u32,
        /// Last of its robots.
        last: u32,
        /// The session the far bridge served before, when it reconnects.
        session: Option<u64>,
    },
    /// A far agent's pose, as it published it.
    Pose(PoseMsg),
    /// A far agent's `done`, after its pose.
    Done(u32),
    /// A far agent's state for the world's checkpoint (an encoded
    /// `swarm_common::run::resume::RobotCheckpoint`), ahead of its pose and `done`.
    State(Vec<u8>),
    /// A far agent's process is gone.
    Gone(u32),
    /// A far monitor's request.
    Control(ControlMsg),
}

/// World's host → far hosts.
#[derive(Clone, Debug, PartialEq, Encode, Decode)]
pub enum Down {
    /// `host` is taken in: here is the run's announcement.
    Welcome {
        /// The host welcomed.
        host: String,
        /// The world's announcement, as it published it.
        announcement: Vec<u8>,
        /// A resumed run's states (a `swarm_common::run::resume::table`), for the far agents to take
        /// their robots up from.
        resume: Option<Vec<u8>>,
    },
    /// `host` is refused, and why.
    Refused {
        /// The host refused.
        host: String,
        /// One line.
        reason: String,
    },
    /// A tick, after the relay snapshot it needs (empty before the first snapshot).
    Tick {
        /// Every robot's pose at the tick's step.
        snapshot: Vec<PoseMsg>,
        /// The tick (boxed: a roster is half a kilobyte).
        tick: Box<TickMsg>,
    },
    /// An admission of a far robot.
    Admit(Box<AdmitMsg>),
    /// The world's status, for far monitors.
    Status(StatusMsg),
    /// The run is over without a last tick (the world died, or this bridge was stopped): far
    /// hosts leave at once instead of waiting for the link to come back.
    Ended {
        /// One line.
        reason: String,
    },
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_BATCH>()
}

/// Encodes a batch.
pub fn encode<T: Encode>(batch: &[T]) -> Vec<u8> {
    bincode::encode_to_vec(batch, config()).unwrap_or_default()
}

/// Decodes a batch, or says why not.
pub fn decode<T: Decode<()>>(bytes: &[u8]) -> Result<Vec<T>, String> {
    if bytes.len() > MAX_BATCH {
        return Err(format!("a batch of {} bytes is too long", bytes.len()));
    }
    match bincode::decode_from_slice(bytes, config()) {
        Ok((batch, used)) if used == bytes.len() => Ok(batch),
        Ok(_) => Err("trailing bytes after a batch".into()),
        Err(e) => Err(e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_round_trip() {
        let up = vec![
            Up::Hello {
                protocol: PROTOCOL,
                host: "b".into(),
                first: 3,
                last: 4,
                session: None,
            },
            Up::Pose(PoseMsg {
                id: 3,
                x: -1.5,
                ..PoseMsg::default()
            }),
            Up::State(vec![1, 2, 3]),
            Up::Done(3),
        ];
        assert_eq!(decode::<Up>(&encode(&up)).unwrap(), up);
        let down = vec![Down::Tick {
            snapshot: vec![PoseMsg::default(); 3],
            tick: Box::default(),
        }];
        assert_eq!(decode::<Down>(&encode(&down)).unwrap(), down);
    }

    #[test]
    fn garbage_is_refused_not_believed() {
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        let good = encode(&[Up::Done(7), Up::Gone(2)]);
        for case in 0..20_000 {
            let mut b = good.clone();
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let at = usize::try_from(rng % b.len() as u64).unwrap();
            b[at] = rng.to_le_bytes()[case % 8];
            b.truncate(b.len() - usize::from(case % 3 == 0));
            let _ = decode::<Up>(&b);
        }
        // A length claiming far more than was sent is refused without allocating it.
        assert!(decode::<Down>(&[0xfd, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f]).is_err());
    }
}
