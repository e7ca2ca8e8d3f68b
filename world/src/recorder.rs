//! Writing run records (`--record FILE`) and exporting them (`swarm-world export`). The format
//! is `swarm_common::record`; this is the file side of it.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use swarm_common::config::Config;
use swarm_common::record::{Frame, MAGIC, Record, RobotRecord, VERSION, encode};
use swarm_common::state::Behaviour;

use crate::summary::Event;

/// Steps between two flushes: a crash loses at most this many.
pub const FLUSH_EVERY: u64 = 100;

/// A record being written.
pub struct Recorder {
    out: BufWriter<File>,
    path: PathBuf,
    unflushed: u64,
    events_written: usize,
}

impl Recorder {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, cfg: &Config, backend: &str) -> anyhow::Result<Self> {
        let file = File::create(path)
            .with_context(|| format!("cannot create the record {}", path.display()))?;
        let mut r = Self {
            out: BufWriter::new(file),
            path: path.to_owned(),
            unflushed: 0,
            events_written: 0,
        };
        r.write(MAGIC)?;
        r.frame(&Frame::Header {
            version: VERSION,
            config_toml: cfg.to_toml(),
            backend: backend.to_owned(),
        })?;
        r.flush()?;
        Ok(r)
    }

    fn write(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        self.out
            .write_all(bytes)
            .with_context(|| format!("cannot write the record {}", self.path.display()))
    }

    fn frame(&mut self, f: &Frame) -> anyhow::Result<()> {
        self.write(&encode(f))
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .with_context(|| format!("cannot write the record {}", self.path.display()))?;
        self.unflushed = 0;
        Ok(())
    }

    /// Records the robots present at `step`.
    pub fn step(&mut self, step: u64, robots: Vec<RobotRecord>) -> anyhow::Result<()> {
        self.frame(&Frame::Step { step, robots })?;
        self.unflushed += 1;
        if self.unflushed >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Records the events of `all` not yet written.
    pub fn events(&mut self, all: &[Event]) -> anyhow::Result<()> {
        for e in &all[self.events_written.min(all.len())..] {
            let f = Frame::Event {
                tick: e.tick,
                id: e.id,
                kind: e.kind.clone(),
                detail: e.detail.clone(),
            };
            self.frame(&f)?;
        }
        self.events_written = all.len();
        Ok(())
    }

    /// Ends the record and makes it durable.
    pub fn finish(mut self, steps: u64, trajectory_digest: &str) -> anyhow::Result<()> {
        self.frame(&Frame::End {
            steps,
            trajectory_digest: trajectory_digest.to_owned(),
        })?;
        self.flush()?;
        self.out
            .get_ref()
            .sync_all()
            .with_context(|| format!("cannot sync the record {}", self.path.display()))
    }
}

/// A robot's record entry.
pub fn robot(id: u32, x: f64, y: f64, theta: f64, behaviour: Behaviour) -> RobotRecord {
    RobotRecord {
        id,
        x,
        y,
        theta,
        behaviour: u8::try_from(behaviour.index()).expect("4 behaviours"),
    }
}

/// Reads a record file.
pub fn read(path: &Path) -> anyhow::Result<Record> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read the record {}", path.display()))?;
    Record::decode(&bytes).map_err(|e| crate::UsageError(format!("{}: {e}", path.display())).into())
}

/// Writes `rec` as CSV, one row per robot per step; returns the digest of what was written.
/// Doubles are printed in Rust's shortest round-trip form, so the CSV gives the same digest.
pub fn export_csv(rec: &Record, path: &Path) -> anyhow::Result<String> {
    let two_state = rec
        .config_toml()
        .and_then(|t| Config::from_toml(t, "record").ok())
        .is_some_and(|c| c.model == swarm_common::config::Model::Pair);
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = BufWriter::new(file);
    let io = |e: std::io::Error| anyhow::anyhow!("cannot write {}: {e}", path.display());
    writeln!(out, "step,id,x,y,theta,state,behaviour").map_err(io)?;
    for (step, robots) in rec.steps() {
        for r in robots {
            let b = Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free);
            writeln!(
                out,
                "{step},{},{:?},{:?},{:?},{},{}",
                r.id,
                r.x,
                r.y,
                r.theta,
                b.dissertation_code(two_state),
                b.name()
            )
            .map_err(io)?;
        }
    }
    out.flush().map_err(io)?;
    Ok(rec.digest().hex())
}
