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

use crate::event::{Event, EventKind};
use crate::id::RobotId;

/// The first bytes of every record.
pub const MAGIC: &[u8; 8] = b"SWARMREC";
/// The version this code writes and reads.
pub const VERSION: u32 = 1;
/// Frames larger than this are refused as corrupt: a step of 4,096 robots is about 150 KiB and
/// a header holds at most a configuration of [`crate::config::MAX_CONFIG_BYTES`].
pub const MAX_FRAME: u32 = 8 << 20;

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
        1024, 4096, 16_384, 65_536, 262_144, 1_048_576, 4_194_304, 16_777_216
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
    /// [`crate::state::Behaviour::index`] of the command that brought it here.
    pub behaviour: u8,
}

impl RobotRecord {
    /// Where the robot was.
    pub fn position(&self) -> crate::geometry::Position {
        crate::geometry::position(self.x, self.y)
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
        /// [`crate::event::EventKind::name`]: a name, not a variant index, so a reader of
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

/// Why a reader stopped before the end of the bytes, if it did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stop {
    /// Byte offset of the frame that could not be taken.
    pub offset: usize,
    /// What was wrong with it.
    pub reason: String,
}

/// A record read back: every whole frame, and where reading stopped if not at a clean end.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The frames, in order.
    pub frames: Vec<Frame>,
    /// Set when the bytes ended inside a frame or a frame was corrupt.
    pub stop: Option<Stop>,
}

/// A file that is not a record at all.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordError {
    /// Wrong magic.
    #[error("not a swarm record (it does not start with SWARMREC)")]
    NotARecord,
    /// A version this code does not read.
    #[error("record version {0} is not supported (this build reads version {VERSION})")]
    Version(u32),
}

/// A record whose frames read back but whose content cannot be a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordInvalid {
    /// The header did not survive.
    #[error("the record has no header")]
    NoHeader,
    /// The first frame is there but damaged.
    #[error("the record's header is damaged ({0})")]
    DamagedHeader(String),
    /// A header after the first frame: two runs in one file, or a forged one.
    #[error("frame {0} is a second header: a record holds one run")]
    SecondHeader(usize),
    /// A step past the run's last.
    #[error("step {step} is past the run's last step, {steps}")]
    PastTheEnd {
        /// The step.
        step: u64,
        /// Steps of the run.
        steps: u64,
    },
    /// A robot twice in one step.
    #[error("step {step} has robot {id} twice")]
    Duplicate {
        /// The step.
        step: u64,
        /// The robot.
        id: RobotId,
    },
    /// The configuration does not parse or breaks a rule.
    #[error("the record's configuration is not valid: {0}")]
    Config(#[from] crate::config::ConfigError),
    /// A step names a robot the run does not have.
    #[error("step {step} has robot {id}, but the run has {robots} robots")]
    UnknownRobot {
        /// The step.
        step: u64,
        /// The robot.
        id: RobotId,
        /// Robots of the run.
        robots: usize,
    },
    /// A step has a pose that is not finite.
    #[error("step {step}: robot {id} has a non-finite pose ({x}, {y}, {theta})")]
    NotFinite {
        /// The step.
        step: u64,
        /// The robot.
        id: RobotId,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// θ.
        theta: f64,
    },
    /// Steps out of order, or more than the configuration allows.
    #[error("step {step} follows step {previous}: steps must increase")]
    StepOrder {
        /// The step.
        step: u64,
        /// The step before it.
        previous: u64,
    },
}

impl Record {
    /// Reads `bytes`, taking every whole, intact frame.
    pub fn decode(bytes: &[u8]) -> Result<Self, RecordError> {
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(RecordError::NotARecord);
        }
        let mut rec = Self::default();
        let mut at = MAGIC.len();
        while at < bytes.len() {
            let rest = &bytes[at..];
            let stop = |reason: String| Some(Stop { offset: at, reason });
            if rest.len() < 8 {
                rec.stop = stop(format!("torn frame header: {} of 8 bytes", rest.len()));
                break;
            }
            let len = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes"));
            let crc = u32::from_le_bytes(rest[4..8].try_into().expect("4 bytes"));
            if len > MAX_FRAME {
                rec.stop = stop(format!("frame length {len} is not plausible"));
                break;
            }
            let len = len as usize;
            if rest.len() < 8 + len {
                rec.stop = stop(format!(
                    "torn frame: {} of {len} payload bytes",
                    rest.len() - 8
                ));
                break;
            }
            let payload = &rest[8..8 + len];
            if crc32fast::hash(payload) != crc {
                rec.stop = stop("checksum mismatch".to_owned());
                break;
            }
            match decode_frame(payload) {
                Ok(frame) => {
                    if let Frame::Header { version, .. } = &frame
                        && *version != VERSION
                    {
                        return Err(RecordError::Version(*version));
                    }
                    rec.frames.push(frame);
                }
                Err(e) => {
                    rec.stop = stop(format!("undecodable frame: {e}"));
                    break;
                }
            }
            at += 8 + len;
        }
        Ok(rec)
    }

    /// The steps, in order.
    pub fn steps(&self) -> impl Iterator<Item = (u64, &[RobotRecord])> {
        self.frames.iter().filter_map(|f| match f {
            Frame::Step { step, robots } => Some((*step, robots.as_slice())),
            _ => None,
        })
    }

    /// The APF models' ideal points per step, in order.
    pub fn ideals(&self) -> impl Iterator<Item = (u64, &[(f64, f64)])> {
        self.frames.iter().filter_map(|f| match f {
            Frame::Ideal { step, points } => Some((*step, points.as_slice())),
            _ => None,
        })
    }

    /// The robot events, in order; a kind this build does not know is skipped.
    pub fn events(&self) -> impl Iterator<Item = Event> + '_ {
        self.frames.iter().filter_map(|f| match f {
            Frame::Event {
                tick,
                id,
                kind,
                detail,
            } => Some(Event {
                tick: *tick,
                id: *id,
                kind: EventKind::from_name(kind)?,
                detail: detail.clone(),
            }),
            _ => None,
        })
    }

    /// The configuration, if the header survived.
    pub fn config_toml(&self) -> Option<&str> {
        self.frames.iter().find_map(|f| match f {
            Frame::Header { config_toml, .. } => Some(config_toml.as_str()),
            _ => None,
        })
    }

    /// Checks that the record describes a run that can be replayed, reported and exported: a
    /// header with a valid configuration, steps in increasing order, only robots of the run,
    /// finite poses. Returns the configuration.
    pub fn validate(&self) -> Result<crate::config::Config, RecordInvalid> {
        match self.frames.first() {
            Some(Frame::Header { .. }) => {}
            // Nothing read back, and reading stopped at the first frame: it is the header
            // that is damaged.
            None if self.stop.as_ref().is_some_and(|s| s.offset == MAGIC.len()) => {
                let why = self.stop.as_ref().map_or("", |s| s.reason.as_str());
                return Err(RecordInvalid::DamagedHeader(why.to_owned()));
            }
            _ => return Err(RecordInvalid::NoHeader),
        }
        if let Some(i) = self
            .frames
            .iter()
            .skip(1)
            .position(|f| matches!(f, Frame::Header { .. }))
        {
            return Err(RecordInvalid::SecondHeader(i + 2));
        }
        let cfg = crate::config::Config::from_toml(
            self.config_toml().ok_or(RecordInvalid::NoHeader)?,
            "record",
        )?;
        cfg.validate()?;
        let robots = cfg.robots.len();
        let mut previous: Option<u64> = None;
        // The last step each robot was seen in (one more than the step, 0 for never): a robot
        // twice in a step is found without clearing a table per step.
        let mut seen_in = vec![0u64; robots];
        for (step, rs) in self.steps() {
            if let Some(p) = previous
                && step <= p
            {
                return Err(RecordInvalid::StepOrder { step, previous: p });
            }
            if step > cfg.steps {
                return Err(RecordInvalid::PastTheEnd {
                    step,
                    steps: cfg.steps,
                });
            }
            previous = Some(step);
            for r in rs {
                if r.id.index() >= robots {
                    return Err(RecordInvalid::UnknownRobot {
                        step,
                        id: r.id,
                        robots,
                    });
                }
                let mark = &mut seen_in[r.id.index()];
                if *mark == step + 1 {
                    return Err(RecordInvalid::Duplicate { step, id: r.id });
                }
                *mark = step + 1;
                if !(r.x.is_finite() && r.y.is_finite() && r.theta.is_finite()) {
                    return Err(RecordInvalid::NotFinite {
                        step,
                        id: r.id,
                        x: r.x,
                        y: r.y,
                        theta: r.theta,
                    });
                }
            }
        }
        Ok(cfg)
    }

    /// The trajectory digest of the steps read (the digest of `run --json`).
    pub fn digest(&self) -> crate::digest::TrajectoryDigest {
        let mut d = crate::digest::TrajectoryDigest::default();
        for (step, robots) in self.steps() {
            for r in robots {
                d.add(step, r.id, r.x, r.y, r.theta);
            }
        }
        d
    }

    /// How the record ends, in words.
    pub fn ending(&self) -> String {
        let last = self
            .steps()
            .last()
            .map_or("no step".to_owned(), |(s, _)| format!("step {s}"));
        match (
            &self.stop,
            self.frames.iter().any(|f| matches!(f, Frame::End { .. })),
        ) {
            (Some(s), _) => format!(
                "read up to {last}; stopped at byte {}: {}",
                s.offset, s.reason
            ),
            (None, true) => format!("complete, up to {last}"),
            (None, false) => format!(
                "read up to {last}; the writer stopped without ending the record (a crash?)"
            ),
        }
    }
}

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
        assert_eq!(rec.frames.len(), 4);
        assert!(rec.stop.is_none());
        assert_eq!(rec.steps().count(), 3);
        assert!(rec.ending().contains("without ending"));
    }

    #[test]
    fn every_cut_of_the_tail_is_detected_never_misread() {
        let full = sample();
        let whole = Record::decode(&full).unwrap();
        for cut in MAGIC.len()..full.len() {
            let rec = Record::decode(&full[..cut]).unwrap();
            // Only whole frames come back, and they are the first ones of the full record.
            assert!(rec.frames.len() < whole.frames.len() || cut == full.len());
            assert_eq!(rec.frames[..], whole.frames[..rec.frames.len()]);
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
