//! The run record: a versioned, framed binary format (serde + bincode) that survives a crash.
//!
//! A record is the 8-byte magic `SWARMREC` followed by frames. Each frame is its payload length
//! (`u32` LE), the CRC-32 of the payload (`u32` LE) and the payload, a bincode-encoded
//! [`Frame`]. The writer flushes at least every 100 steps, so a `kill -9` loses at most that
//! many; a reader takes every whole frame whose checksum holds and reports where and why it
//! stopped: a torn tail (a frame cut short), a bad checksum, or the end of the file. It never
//! misreads a torn frame as data. This module only encodes and decodes bytes; files are the
//! world's business.

use serde::{Deserialize, Serialize};

use crate::model::id::RobotId;

/// The first bytes of every record.
pub const MAGIC: &[u8; 8] = b"SWARMREC";
/// The version this code writes. Version 2 keeps a checkpoint's random streams as their seeds
/// and the words drawn since, where version 1 kept their 624 words; their other frames are
/// the same.
pub const VERSION: u32 = 2;
/// The oldest version this code reads: every frame of version 1 reads, but its checkpoints do
/// not resume.
pub const OLDEST_READ: u32 = 1;
/// Frames larger than this are refused as corrupt: a step of 4,096 robots is about 150 KiB, one
/// of 100,000 about 3.6 MiB, and a header holds at most a configuration of
/// [`crate::run::config::MAX_CONFIG_BYTES`].
pub const MAX_FRAME: u32 = 32 << 20;

/// Decodes one frame's payload. Every length inside it (a string, a list of robots) is checked
/// against a limit that is the payload's own size rounded up to a power of four, before
/// anything is allocated: a forged length cannot make the reader allocate more than a few
/// times what it read.
fn decode_frame(payload: &[u8]) -> Result<Frame, bincode::error::DecodeError> {
    use bincode::config::standard;
    macro_rules! within {
        ($($limit:literal),*) => {
            $(
                if payload.len() <= $limit {
                    return bincode::decode_from_slice::<Frame, _>(
                        payload,
                        standard().with_limit::<$limit>(),
                    )
                    .map(|(f, _)| f);
                }
            )*
        };
    }
    within!(
        1024, 4096, 16_384, 65_536, 262_144, 1_048_576, 4_194_304, 16_777_216, 67_108_864
    );
    Err(bincode::error::DecodeError::LimitExceeded)
}

/// One robot at one step.
#[derive(
    Clone, Copy, Debug, PartialEq, Serialize, Deserialize, bincode::Encode, bincode::Decode,
)]
pub struct RobotRecord {
    /// Robot id (a 0 on file is corrupt and fails to decode).
    pub id: RobotId,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians.
    pub theta: f64,
    /// [`crate::model::state::Behaviour::index`] of the command that brought it here.
    pub behaviour: u8,
}

impl RobotRecord {
    /// Where the robot was.
    pub fn position(&self) -> crate::model::geometry::Position {
        crate::model::geometry::position(self.x, self.y)
    }
}

/// One frame of a record. Frames are bincode's own encoding (its derive, not serde's), whose
/// decoder checks every length against the limit before it allocates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, bincode::Encode, bincode::Decode)]
pub enum Frame {
    /// The run: format version, configuration (as `--print-config` writes it), backend.
    Header {
        /// Format version.
        version: u32,
        /// The effective configuration, TOML.
        config_toml: String,
        /// `in-process` or `processes`.
        backend: String,
    },
    /// Every robot present at a step.
    Step {
        /// The step.
        step: u64,
        /// The robots, in id order.
        robots: Vec<RobotRecord>,
    },
    /// Article 2: the ideal gradient-following point of every start at a step, in start
    /// order (written only for the APF models).
    Ideal {
        /// The step.
        step: u64,
        /// `(x, y)` per start, metres.
        points: Vec<(f64, f64)>,
    },
    /// Something that happened to a robot.
    Event {
        /// Tick.
        tick: u64,
        /// Robot id.
        id: RobotId,
        /// [`crate::run::event::EventKind::name`]: a name, not a variant index, so a reader of
        /// another build still reads the kinds it knows.
        kind: String,
        /// Detail.
        detail: String,
    },
    /// The run ended normally.
    End {
        /// Steps run.
        steps: u64,
        /// The run's trajectory digest.
        trajectory_digest: String,
    },
    // Appended after every kind an earlier build wrote: a kind is encoded as its place here.
    /// Everything needed to go on from `step` ([`crate::run::sim::Checkpoint`], encoded).
    Checkpoint {
        /// The step it was taken at.
        step: u64,
        /// The checkpoint's bytes.
        state: Vec<u8>,
    },
    /// The record is the rest of a run resumed from another record's checkpoint.
    Parent {
        /// The record resumed from, as the resuming command named it.
        record: String,
        /// The step of the checkpoint it resumed from.
        step: u64,
    },
}

/// A checkpoint's state as bytes: bincode, through serde (every checkpoint of either backend).
pub fn encode_state<T: Serialize>(state: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(state, bincode::config::standard())
        .expect("a checkpoint's state always encodes")
}

/// A state [`encode_state`] made, and how many bytes it took: every length inside is checked
/// against `LIMIT` before anything is allocated, since a record is input. `what` names it in
/// the error.
pub fn decode_state<T: serde::de::DeserializeOwned, const LIMIT: usize>(
    bytes: &[u8],
    what: &str,
) -> Result<(T, usize), String> {
    bincode::serde::decode_from_slice(bytes, bincode::config::standard().with_limit::<LIMIT>())
        .map_err(|e| format!("{what} does not decode: {e}"))
}

/// Encodes one frame with its length and checksum.
pub fn encode(frame: &Frame) -> Vec<u8> {
    let payload =
        bincode::encode_to_vec(frame, bincode::config::standard()).expect("frames always encode");
    let len = u32::try_from(payload.len()).expect("frames are far below 4 GiB");
    let mut out = Vec::with_capacity(payload.len() + 8);
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

pub mod diff;
mod read;

pub use self::read::{FrameRef, Record, RecordError, RecordInvalid, Stop};

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend(encode(&Frame::Header {
            version: VERSION,
            config_toml: "seed = 1\n".into(),
            backend: "in-process".into(),
        }));
        for step in 0..3 {
            let robots = vec![RobotRecord {
                id: RobotId::FIRST,
                x: 0.1 * step as f64,
                y: -1.0,
                theta: 0.5,
                behaviour: 2,
            }];
            bytes.extend(encode(&Frame::Step { step, robots }));
        }
        bytes
    }

    fn step(step: u64, ids: &[usize]) -> Vec<u8> {
        let robots = ids
            .iter()
            .map(|&i| RobotRecord {
                id: RobotId::from_index(i),
                x: 0.0,
                y: 0.0,
                theta: 0.0,
                behaviour: 0,
            })
            .collect();
        encode(&Frame::Step { step, robots })
    }

    #[test]
    fn issue_21_what_no_run_writes_is_refused_by_the_validator() {
        let header = |steps: u64| {
            encode(&Frame::Header {
                version: VERSION,
                config_toml: format!("preset = \"demo\"\nsteps = {steps}\n"),
                backend: "in-process".into(),
            })
        };
        let of = |frames: &[Vec<u8>]| {
            let mut bytes = MAGIC.to_vec();
            for f in frames {
                bytes.extend(f);
            }
            Record::decode(&bytes).unwrap().validate()
        };
        assert!(of(&[header(5), step(0, &[0, 1]), step(5, &[0, 1])]).is_ok());
        assert!(matches!(
            of(&[header(5), step(0, &[0, 1, 0])]),
            Err(RecordInvalid::Duplicate { step: 0, .. })
        ));
        assert!(matches!(
            of(&[header(5), step(0, &[0]), step(u64::MAX, &[0])]),
            Err(RecordInvalid::PastTheEnd {
                step: u64::MAX,
                steps: 5
            })
        ));
        assert!(matches!(
            of(&[header(5), step(0, &[0]), header(5)]),
            Err(RecordInvalid::SecondHeader(3))
        ));
        // A header whose checksum is wrong is a damaged header, not a missing one.
        let mut bad = header(5);
        bad[4] ^= 1;
        let e = of(&[bad, step(0, &[0])]).unwrap_err();
        assert!(
            matches!(&e, RecordInvalid::DamagedHeader(why) if why.contains("checksum")),
            "{e}"
        );
        assert!(matches!(of(&[step(0, &[0])]), Err(RecordInvalid::NoHeader)));
    }

    #[test]
    fn frames_written_through_serde_by_earlier_builds_still_read() {
        for f in [
            Frame::Header {
                version: VERSION,
                config_toml: "seed = 1\n".into(),
                backend: "processes".into(),
            },
            Frame::Step {
                step: 7,
                robots: vec![RobotRecord {
                    id: RobotId::from_index(300),
                    x: -1.5,
                    y: 2.0e9,
                    theta: 0.1,
                    behaviour: 1,
                }],
            },
            Frame::Ideal {
                step: 3,
                points: vec![(1.0, 2.0)],
            },
        ] {
            let old = bincode::serde::encode_to_vec(&f, bincode::config::standard()).unwrap();
            assert_eq!(old, encode(&f)[8..]);
            assert_eq!(decode_frame(&old).unwrap(), f);
        }
    }

    #[test]
    fn a_record_reads_back_exactly() {
        let rec = Record::decode(&sample()).unwrap();
        assert_eq!(rec.frame_count(), 4);
        assert!(rec.stop.is_none());
        assert_eq!(rec.steps().count(), 3);
        assert!(rec.ending().contains("without ending"));
    }

    #[test]
    fn every_cut_of_the_tail_is_detected_never_misread() {
        let full = sample();
        let frames = |rec: &Record| rec.frames().map(FrameRef::to_frame).collect::<Vec<_>>();
        let whole = frames(&Record::decode(&full).unwrap());
        for cut in MAGIC.len()..full.len() {
            let rec = Record::decode(&full[..cut]).unwrap();
            // Only whole frames come back, and they are the first ones of the full record.
            let got = frames(&rec);
            assert!(got.len() < whole.len() || cut == full.len());
            assert_eq!(got[..], whole[..got.len()]);
            let on_boundary = rec.stop.is_none();
            assert!(
                on_boundary || rec.stop.as_ref().unwrap().reason.contains("torn"),
                "{cut}: {:?}",
                rec.stop
            );
        }
    }

    #[test]
    fn a_flipped_bit_is_caught_by_the_checksum() {
        let mut bytes = sample();
        let n = bytes.len();
        bytes[n - 3] ^= 0x10;
        let rec = Record::decode(&bytes).unwrap();
        assert_eq!(rec.stop.as_ref().unwrap().reason, "checksum mismatch");
        assert_eq!(rec.steps().count(), 2);
    }

    #[test]
    fn something_else_is_not_a_record() {
        assert_eq!(Record::decode(b"hello world"), Err(RecordError::NotARecord));
    }
}
