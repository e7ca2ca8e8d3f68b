//! Reading a record back: frame by frame from any reader, into tables that hold each frame's
//! content once, with no per-frame allocation. A record takes about 1.2 to 1.6 times its size in
//! memory whatever its frames are (10 million empty steps took 5 times their size as a list of
//! frames), and the bytes themselves are never held whole.

use std::io::Read;

use super::{Frame, MAGIC, MAX_FRAME, OLDEST_READ, RobotRecord, VERSION, decode_frame};
use crate::model::id::RobotId;
use crate::run::event::{Event, EventKind};

/// Why a reader stopped before the end of the bytes, if it did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stop {
    /// Byte offset of the frame that could not be taken.
    pub offset: usize,
    /// What was wrong with it.
    pub reason: String,
}

/// A file that is not a record at all.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordError {
    /// Wrong magic.
    #[error("not a swarm record (it does not start with SWARMREC)")]
    NotARecord,
    /// A version this code does not read.
    #[error(
        "record version {0} is not supported (this build reads versions {OLDEST_READ} to {VERSION})"
    )]
    Version(u32),
    /// The bytes could not be read.
    #[error("cannot read the record: {0}")]
    Io(String),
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
    Config(#[from] crate::run::config::ConfigError),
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

/// Where one frame's content sits in the tables of a [`Record`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Entry {
    Header(u32),
    Step { step: u64, start: u32, len: u32 },
    Ideal { step: u64, start: u32, len: u32 },
    Event(u32),
    End(u32),
    Checkpoint(u32),
    Parent(u32),
}

#[derive(Clone, Debug, PartialEq)]
struct Header {
    version: u32,
    config_toml: String,
    backend: String,
}

#[derive(Clone, Debug, PartialEq)]
struct EventFrame {
    tick: u64,
    id: RobotId,
    kind: String,
    detail: String,
}

/// A record read back: every whole frame, and where reading stopped if not at a clean end.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The frames in file order.
    entries: Vec<Entry>,
    /// Every step's robots, one step after the other.
    robots: Vec<RobotRecord>,
    /// Every ideal frame's points, one after the other.
    points: Vec<(f64, f64)>,
    headers: Vec<Header>,
    events: Vec<EventFrame>,
    ends: Vec<(u64, String)>,
    checkpoints: Vec<(u64, Vec<u8>)>,
    parents: Vec<(String, u64)>,
    /// Set when the bytes ended inside a frame or a frame was corrupt.
    pub stop: Option<Stop>,
}

/// One frame of a [`Record`], borrowed from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameRef<'a> {
    /// See [`Frame::Header`].
    Header {
        /// Format version.
        version: u32,
        /// The effective configuration, TOML.
        config_toml: &'a str,
        /// `in-process` or `processes`.
        backend: &'a str,
    },
    /// See [`Frame::Step`].
    Step {
        /// The step.
        step: u64,
        /// The robots.
        robots: &'a [RobotRecord],
    },
    /// See [`Frame::Ideal`].
    Ideal {
        /// The step.
        step: u64,
        /// `(x, y)` per start, metres.
        points: &'a [(f64, f64)],
    },
    /// See [`Frame::Event`].
    Event {
        /// Tick.
        tick: u64,
        /// Robot id.
        id: RobotId,
        /// The kind's name.
        kind: &'a str,
        /// Detail.
        detail: &'a str,
    },
    /// See [`Frame::End`].
    End {
        /// Steps run.
        steps: u64,
        /// The run's trajectory digest.
        trajectory_digest: &'a str,
    },
    /// See [`Frame::Checkpoint`].
    Checkpoint {
        /// The step it was taken at.
        step: u64,
        /// The checkpoint's bytes.
        state: &'a [u8],
    },
    /// See [`Frame::Parent`].
    Parent {
        /// The record resumed from.
        record: &'a str,
        /// The step of its checkpoint.
        step: u64,
    },
}

impl FrameRef<'_> {
    /// The frame as it was written.
    pub fn to_frame(self) -> Frame {
        match self {
            Self::Header {
                version,
                config_toml,
                backend,
            } => Frame::Header {
                version,
                config_toml: config_toml.to_owned(),
                backend: backend.to_owned(),
            },
            Self::Step { step, robots } => Frame::Step {
                step,
                robots: robots.to_vec(),
            },
            Self::Ideal { step, points } => Frame::Ideal {
                step,
                points: points.to_vec(),
            },
            Self::Event {
                tick,
                id,
                kind,
                detail,
            } => Frame::Event {
                tick,
                id,
                kind: kind.to_owned(),
                detail: detail.to_owned(),
            },
            Self::End {
                steps,
                trajectory_digest,
            } => Frame::End {
                steps,
                trajectory_digest: trajectory_digest.to_owned(),
            },
            Self::Checkpoint { step, state } => Frame::Checkpoint {
                step,
                state: state.to_vec(),
            },
            Self::Parent { record, step } => Frame::Parent {
                record: record.to_owned(),
                step,
            },
        }
    }
}

/// Makes room for `extra` more items, growing by an eighth rather than doubling: a table that
/// is most of a record's memory never holds twice what it needs.
fn grow<T>(v: &mut Vec<T>, extra: usize) {
    if v.capacity() - v.len() < extra {
        v.reserve_exact(extra.max(v.len() / 8).max(64));
    }
}

/// Where the items `from..` of a table sit, as an entry holds it. The tables of a record of at
/// most 4 GiB hold far fewer than 2³² items; a longer one is cut short rather than misread.
fn span(from: usize, len: usize) -> Option<(u32, u32)> {
    Some((u32::try_from(from).ok()?, u32::try_from(len).ok()?))
}

/// Reads into `buf` until it is full or the bytes end; returns how many were read.
fn fill(r: &mut impl Read, buf: &mut [u8]) -> Result<usize, RecordError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(RecordError::Io(e.to_string())),
        }
    }
    Ok(got)
}

/// Reads a payload of `len` bytes into `buf` in pieces, so that a forged length costs no more
/// memory than the bytes that are really there; returns how many were read.
fn fill_payload(r: &mut impl Read, buf: &mut Vec<u8>, len: usize) -> Result<usize, RecordError> {
    const PIECE: usize = 64 << 10;
    buf.clear();
    while buf.len() < len {
        let from = buf.len();
        buf.resize(from + PIECE.min(len - from), 0);
        let got = fill(r, &mut buf[from..])?;
        if from + got < buf.len() {
            buf.truncate(from + got);
            break;
        }
    }
    Ok(buf.len())
}

impl Record {
    /// Reads `bytes`, taking every whole, intact frame.
    pub fn decode(bytes: &[u8]) -> Result<Self, RecordError> {
        Self::read_from(bytes)
    }

    /// Reads a record from `r` frame by frame, taking every whole, intact frame; at most one
    /// frame's bytes are held at a time.
    pub fn read_from(mut r: impl Read) -> Result<Self, RecordError> {
        let mut magic = [0u8; 8];
        if fill(&mut r, &mut magic)? < MAGIC.len() || &magic != MAGIC {
            return Err(RecordError::NotARecord);
        }
        let mut rec = Self::default();
        let mut at = MAGIC.len();
        let mut payload = Vec::new();
        loop {
            let stop = |reason: String| Some(Stop { offset: at, reason });
            let mut head = [0u8; 8];
            let got = fill(&mut r, &mut head)?;
            if got == 0 {
                break;
            }
            if got < head.len() {
                rec.stop = stop(format!("torn frame header: {got} of 8 bytes"));
                break;
            }
            let len = u32::from_le_bytes(head[..4].try_into().expect("4 bytes"));
            let crc = u32::from_le_bytes(head[4..].try_into().expect("4 bytes"));
            if len > MAX_FRAME {
                rec.stop = stop(format!("frame length {len} is not plausible"));
                break;
            }
            let len = len as usize;
            let got = fill_payload(&mut r, &mut payload, len)?;
            if got < len {
                rec.stop = stop(format!("torn frame: {got} of {len} payload bytes"));
                break;
            }
            if crc32fast::hash(&payload) != crc {
                rec.stop = stop("checksum mismatch".to_owned());
                break;
            }
            match decode_frame(&payload) {
                Ok(Frame::Header { version, .. })
                    if !(OLDEST_READ..=VERSION).contains(&version) =>
                {
                    return Err(RecordError::Version(version));
                }
                Ok(frame) => {
                    if !rec.push(frame) {
                        rec.stop = stop("the record holds more than this reader can".to_owned());
                        break;
                    }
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

    /// Adds one frame to the tables; false if they cannot hold it.
    fn push(&mut self, frame: Frame) -> bool {
        let entry = match frame {
            Frame::Header {
                version,
                config_toml,
                backend,
            } => {
                let Ok(i) = u32::try_from(self.headers.len()) else {
                    return false;
                };
                self.headers.push(Header {
                    version,
                    config_toml,
                    backend,
                });
                Entry::Header(i)
            }
            Frame::Step { step, robots } => {
                let Some((start, len)) = span(self.robots.len(), robots.len()) else {
                    return false;
                };
                grow(&mut self.robots, robots.len());
                self.robots.extend_from_slice(&robots);
                Entry::Step { step, start, len }
            }
            Frame::Ideal { step, points } => {
                let Some((start, len)) = span(self.points.len(), points.len()) else {
                    return false;
                };
                grow(&mut self.points, points.len());
                self.points.extend_from_slice(&points);
                Entry::Ideal { step, start, len }
            }
            Frame::Event {
                tick,
                id,
                kind,
                detail,
            } => {
                let Ok(i) = u32::try_from(self.events.len()) else {
                    return false;
                };
                grow(&mut self.events, 1);
                self.events.push(EventFrame {
                    tick,
                    id,
                    kind,
                    detail,
                });
                Entry::Event(i)
            }
            Frame::End {
                steps,
                trajectory_digest,
            } => {
                let Ok(i) = u32::try_from(self.ends.len()) else {
                    return false;
                };
                self.ends.push((steps, trajectory_digest));
                Entry::End(i)
            }
            Frame::Checkpoint { step, state } => {
                let Ok(i) = u32::try_from(self.checkpoints.len()) else {
                    return false;
                };
                self.checkpoints.push((step, state));
                Entry::Checkpoint(i)
            }
            Frame::Parent { record, step } => {
                let Ok(i) = u32::try_from(self.parents.len()) else {
                    return false;
                };
                self.parents.push((record, step));
                Entry::Parent(i)
            }
        };
        grow(&mut self.entries, 1);
        self.entries.push(entry);
        true
    }

    /// How many frames were read.
    pub fn frame_count(&self) -> usize {
        self.entries.len()
    }

    /// The frames, in file order.
    pub fn frames(&self) -> impl Iterator<Item = FrameRef<'_>> {
        self.entries.iter().map(|e| self.frame(*e))
    }

    fn frame(&self, e: Entry) -> FrameRef<'_> {
        let slice = |start: u32, len: u32| start as usize..start as usize + len as usize;
        match e {
            Entry::Header(i) => {
                let h = &self.headers[i as usize];
                FrameRef::Header {
                    version: h.version,
                    config_toml: &h.config_toml,
                    backend: &h.backend,
                }
            }
            Entry::Step { step, start, len } => FrameRef::Step {
                step,
                robots: &self.robots[slice(start, len)],
            },
            Entry::Ideal { step, start, len } => FrameRef::Ideal {
                step,
                points: &self.points[slice(start, len)],
            },
            Entry::Event(i) => {
                let ev = &self.events[i as usize];
                FrameRef::Event {
                    tick: ev.tick,
                    id: ev.id,
                    kind: &ev.kind,
                    detail: &ev.detail,
                }
            }
            Entry::End(i) => {
                let (steps, digest) = &self.ends[i as usize];
                FrameRef::End {
                    steps: *steps,
                    trajectory_digest: digest,
                }
            }
            Entry::Checkpoint(i) => {
                let (step, state) = &self.checkpoints[i as usize];
                FrameRef::Checkpoint { step: *step, state }
            }
            Entry::Parent(i) => {
                let (record, step) = &self.parents[i as usize];
                FrameRef::Parent {
                    record,
                    step: *step,
                }
            }
        }
    }

    /// The steps, in order.
    pub fn steps(&self) -> impl Iterator<Item = (u64, &[RobotRecord])> {
        self.frames().filter_map(|f| match f {
            FrameRef::Step { step, robots } => Some((step, robots)),
            _ => None,
        })
    }

    /// The APF models' ideal points per step, in order.
    pub fn ideals(&self) -> impl Iterator<Item = (u64, &[(f64, f64)])> {
        self.frames().filter_map(|f| match f {
            FrameRef::Ideal { step, points } => Some((step, points)),
            _ => None,
        })
    }

    /// The robot events, in order; a kind this build does not know is skipped.
    pub fn events(&self) -> impl Iterator<Item = Event> + '_ {
        self.events.iter().filter_map(|e| {
            Some(Event {
                tick: e.tick,
                id: e.id,
                kind: EventKind::from_name(&e.kind)?,
                detail: e.detail.clone(),
            })
        })
    }

    /// The record this one goes on from, and the step it resumed at, if it is the rest of a
    /// resumed run.
    pub fn parent(&self) -> Option<(&str, u64)> {
        self.parents.first().map(|(r, s)| (r.as_str(), *s))
    }

    /// The steps of the checkpoints read, in file order.
    pub fn checkpoints_at(&self) -> Vec<u64> {
        self.checkpoints.iter().map(|(s, _)| *s).collect()
    }

    /// The last checkpoint read, with its step: where a resumed run goes on from.
    pub fn last_checkpoint(&self) -> Option<(u64, &[u8])> {
        self.checkpoints
            .last()
            .map(|(step, state)| (*step, state.as_slice()))
    }

    /// The backend that wrote the record (`in-process`, `processes`), if the header survived.
    pub fn backend(&self) -> Option<&str> {
        self.headers.first().map(|h| h.backend.as_str())
    }

    /// The format version of the record, if the header survived.
    pub fn version(&self) -> Option<u32> {
        self.headers.first().map(|h| h.version)
    }

    /// The configuration, if the header survived.
    pub fn config_toml(&self) -> Option<&str> {
        self.headers.first().map(|h| h.config_toml.as_str())
    }

    /// Checks that the record describes a run that can be replayed, reported and exported: a
    /// header with a valid configuration, steps in increasing order, only robots of the run,
    /// finite poses. Returns the configuration.
    pub fn validate(&self) -> Result<crate::run::config::Config, RecordInvalid> {
        match self.entries.first() {
            Some(Entry::Header(_)) => {}
            // Nothing read back, and reading stopped at the first frame: it is the header
            // that is damaged.
            None if self.stop.as_ref().is_some_and(|s| s.offset == MAGIC.len()) => {
                let why = self.stop.as_ref().map_or("", |s| s.reason.as_str());
                return Err(RecordInvalid::DamagedHeader(why.to_owned()));
            }
            _ => return Err(RecordInvalid::NoHeader),
        }
        if let Some(i) = self
            .entries
            .iter()
            .skip(1)
            .position(|f| matches!(f, Entry::Header(_)))
        {
            return Err(RecordInvalid::SecondHeader(i + 2));
        }
        let cfg = crate::run::config::Config::from_toml(
            self.config_toml().ok_or(RecordInvalid::NoHeader)?,
            "record",
        )?;
        cfg.validate()?;
        let robots = cfg.robots.len();
        let mut previous: Option<u64> = None;
        // The last step each robot was seen in (one more than the step, 0 for never): a robot
        // twice in a step is found without clearing a table per step.
        let mut seen_in = vec![0u64; robots];
        if let Some(&(step, _)) = self.checkpoints.iter().find(|(s, _)| *s > cfg.steps) {
            return Err(RecordInvalid::PastTheEnd {
                step,
                steps: cfg.steps,
            });
        }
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
    pub fn digest(&self) -> crate::run::digest::TrajectoryDigest {
        let mut d = crate::run::digest::TrajectoryDigest::default();
        for (step, robots) in self.steps() {
            for r in robots {
                d.add(step, r.id, r.x, r.y, r.theta);
            }
        }
        d
    }

    /// The steps run and the trajectory digest its writer ended it with, if it ended.
    pub fn ended_with(&self) -> Option<(u64, &str)> {
        self.ends.last().map(|(s, d)| (*s, d.as_str()))
    }

    /// How the record ends, in words.
    pub fn ending(&self) -> String {
        let last = self
            .steps()
            .last()
            .map_or("no step".to_owned(), |(s, _)| format!("step {s}"));
        match (&self.stop, !self.ends.is_empty()) {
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
