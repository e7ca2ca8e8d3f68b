//! Writing run records (`--record FILE`). The format is `swarm_common::run::record`; this is the
//! file side of it. Frames are encoded and written by one writer thread fed through a bounded
//! crossbeam channel, so the tick path never waits on the disk (unless the disk falls a whole
//! channel behind). Every [`FLUSH_EVERY`] steps the writer flushes: a crash loses at most that
//! many steps, and never misreads a torn frame.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::thread::JoinHandle;

use anyhow::{Context as _, anyhow};
use crossbeam::channel::{Receiver, Sender, bounded};
use swarm_common::run::config::Config;
use swarm_common::run::event::Event;
use swarm_common::run::record::{Frame, MAGIC, RobotRecord, VERSION, encode};

/// Steps between two flushes: a crash loses at most this many.
pub const FLUSH_EVERY: u64 = 100;

/// Frames the writer may fall behind before the run waits for it: four flush periods.
const BACKLOG: usize = 400;

enum Msg {
    Frame(Frame),
    Flush,
}

/// A record being written.
pub struct Recorder {
    tx: Option<Sender<Msg>>,
    writer: Option<JoinHandle<anyhow::Result<()>>>,
    unflushed: u64,
    events_written: usize,
}

impl Recorder {
    /// Creates `path` and writes the header.
    pub fn create(
        path: &Path,
        cfg: &Config,
        backend: swarm_common::run::summary::Backend,
    ) -> anyhow::Result<Self> {
        swarm_common::usage::check_output_file(path, "record")?;
        let file = File::create(path)
            .with_context(|| format!("cannot create the record {}", path.display()))?;
        let (tx, rx) = bounded(BACKLOG);
        let path = path.to_owned();
        let writer = std::thread::Builder::new()
            .name("swarm-recorder".into())
            .spawn(move || write_all(BufWriter::new(file), &path, &rx))
            .context("cannot start the record writer")?;
        let mut r = Self {
            tx: Some(tx),
            writer: Some(writer),
            unflushed: 0,
            events_written: 0,
        };
        r.send(Msg::Frame(Frame::Header {
            version: VERSION,
            config_toml: cfg.to_toml(),
            backend: backend.name().to_owned(),
        }))?;
        r.send(Msg::Flush)?;
        Ok(r)
    }

    /// Hands `msg` to the writer; if the writer has stopped, its error.
    fn send(&mut self, msg: Msg) -> anyhow::Result<()> {
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(msg).is_ok());
        if sent {
            Ok(())
        } else {
            Err(self
                .join()
                .err()
                .unwrap_or_else(|| anyhow!("the record writer stopped")))
        }
    }

    /// Closes the channel and waits for the writer, which flushes and syncs what it has.
    fn join(&mut self) -> anyhow::Result<()> {
        self.tx = None;
        match self.writer.take() {
            Some(w) => w
                .join()
                .map_err(|_| anyhow!("the record writer panicked"))?,
            None => Ok(()),
        }
    }

    /// Records the robots present at `step`.
    pub fn step(&mut self, step: u64, robots: Vec<RobotRecord>) -> anyhow::Result<()> {
        self.send(Msg::Frame(Frame::Step { step, robots }))?;
        self.unflushed += 1;
        if self.unflushed >= FLUSH_EVERY {
            self.unflushed = 0;
            self.send(Msg::Flush)?;
        }
        Ok(())
    }

    /// Records a checkpoint taken at `step` and flushes, so that a crash leaves it to resume
    /// from; false (and nothing written) if it is too large for a frame.
    pub fn checkpoint(&mut self, step: u64, state: Vec<u8>) -> anyhow::Result<bool> {
        // The frame's own fields and lengths take a few bytes beyond the state.
        if state.len() + 32 > swarm_common::run::record::MAX_FRAME as usize {
            return Ok(false);
        }
        self.send(Msg::Frame(Frame::Checkpoint { step, state }))?;
        self.unflushed = 0;
        self.send(Msg::Flush)?;
        Ok(true)
    }

    /// Records that this is the rest of the run recorded in `parent`, resumed from its
    /// checkpoint of `step`.
    pub fn parent(&mut self, parent: &Path, step: u64) -> anyhow::Result<()> {
        self.send(Msg::Frame(Frame::Parent {
            record: parent.display().to_string(),
            step,
        }))
    }

    /// Records the APF models' ideal points at `step`.
    pub fn ideal(&mut self, step: u64, points: Vec<(f64, f64)>) -> anyhow::Result<()> {
        self.send(Msg::Frame(Frame::Ideal { step, points }))
    }

    /// Records the events of `all` not yet written.
    pub fn events(&mut self, all: &[Event]) -> anyhow::Result<()> {
        for e in &all[self.events_written.min(all.len())..] {
            self.send(Msg::Frame(Frame::Event {
                tick: e.tick,
                id: e.id,
                kind: e.kind.name().to_owned(),
                detail: e.detail.clone(),
            }))?;
        }
        self.events_written = all.len();
        Ok(())
    }

    /// Writes the events of `all` not yet written, ends the record and makes it durable.
    pub fn finish(
        mut self,
        all: &[Event],
        steps: u64,
        trajectory_digest: &str,
    ) -> anyhow::Result<()> {
        self.events(all)?;
        self.send(Msg::Frame(Frame::End {
            steps,
            trajectory_digest: trajectory_digest.to_owned(),
        }))?;
        self.join()
    }
}

impl Drop for Recorder {
    /// A run that fails still leaves every frame it recorded on disk.
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// The writer thread: every frame in order, flushed on request, synced at the end.
fn write_all(mut out: BufWriter<File>, path: &Path, rx: &Receiver<Msg>) -> anyhow::Result<()> {
    let io = |e: std::io::Error| anyhow!("cannot write the record {}: {e}", path.display());
    out.write_all(MAGIC).map_err(io)?;
    for msg in rx {
        match msg {
            Msg::Frame(f) => out.write_all(&encode(&f)).map_err(io)?,
            Msg::Flush => out.flush().map_err(io)?,
        }
    }
    out.flush().map_err(io)?;
    out.get_ref().sync_all().map_err(io)
}

/// Largest record read: 4 GiB (a 6,000-step run of 4,096 robots is about 750 MiB).
pub const MAX_RECORD_BYTES: u64 = 4 << 30;

/// The size of the regular file at `path` if it has at most `max` bytes; a device, a directory
/// or a larger file is refused with one line before anything is read.
fn bounded_size(path: &Path, max: u64, what: &str) -> anyhow::Result<u64> {
    // The path is the user's: a file that is not there is bad input, not a failure.
    let meta = std::fs::metadata(path).map_err(|e| {
        crate::UsageError(format!("cannot read the {what} {}: {e}", path.display()))
    })?;
    if !meta.is_file() {
        return Err(crate::UsageError(format!(
            "{}: not a regular file, so not a {what}",
            path.display()
        ))
        .into());
    }
    if meta.len() > max {
        return Err(crate::UsageError(format!(
            "{}: {} bytes is too large for a {what} (at most {max})",
            path.display(),
            meta.len()
        ))
        .into());
    }
    Ok(meta.len())
}

/// A reader of no more than a file's size plus one byte, that counts what it read: a file that
/// reads more than its size (one that grows, or a kernel file such as /proc/self/pagemap, of
/// size 0) is refused, so memory never exceeds what the size promised.
struct Sized {
    inner: std::io::Take<File>,
    read: u64,
    size: u64,
}

impl Sized {
    fn open(path: &Path, size: u64, what: &str) -> anyhow::Result<Self> {
        use std::io::Read as _;
        let file = File::open(path)
            .with_context(|| format!("cannot read the {what} {}", path.display()))?;
        Ok(Self {
            inner: file.take(size + 1),
            read: 0,
            size,
        })
    }

    fn check(&self, path: &Path) -> anyhow::Result<()> {
        if self.read > self.size {
            return Err(crate::UsageError(format!(
                "{}: reads more than its size of {} bytes (it grew, or is not a plain file)",
                path.display(),
                self.size
            ))
            .into());
        }
        Ok(())
    }
}

impl std::io::Read for Sized {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        Ok(n)
    }
}

/// Reads the regular file at `path` if it has at most `max` bytes; a device, a directory or a
/// larger file is refused with one line before anything is read.
pub fn read_bounded(path: &Path, max: u64, what: &str) -> anyhow::Result<Vec<u8>> {
    use std::io::Read as _;
    let size = bounded_size(path, max, what)?;
    let mut bytes = Vec::new();
    let mut file = Sized::open(path, size, what)?;
    file.read_to_end(&mut bytes)
        .with_context(|| format!("cannot read the {what} {}", path.display()))?;
    file.check(path)?;
    Ok(bytes)
}

/// Reads and checks the record at `path`: a file that is not a record, or a record that
/// cannot be a run (no header, an invalid configuration, unknown robots, non-finite poses), is
/// the user's error, reported in one line.
///
/// The file is read frame by frame through a buffer: its bytes are never held whole.
pub fn read(path: &Path) -> anyhow::Result<swarm_common::run::record::Record> {
    let size = bounded_size(path, MAX_RECORD_BYTES, "record")?;
    let mut file = std::io::BufReader::with_capacity(64 << 10, Sized::open(path, size, "record")?);
    let rec = swarm_common::run::record::Record::read_from(&mut file);
    file.get_ref().check(path)?;
    let rec = rec.map_err(|e| crate::UsageError(format!("{}: {e}", path.display())))?;
    rec.validate()
        .map_err(|e| crate::UsageError(format!("{}: {e}", path.display())))?;
    Ok(rec)
}
