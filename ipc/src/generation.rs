//! A swarm's generation: a random word in the iceoryx2 prefix of everything the swarm puts in
//! `/dev/shm`, drawn anew each time the swarm starts from nothing.
//!
//! `/dev/shm` is writable by every user, and iceoryx2 makes one file there whose name follows
//! from the prefix alone: the node counter (`<prefix>…_node.<version>.global_mgmt`). With a
//! prefix that follows from the user, the domain and the swarm name, another user could make
//! that file first and keep the swarm from starting, for good (the sticky bit keeps the swarm's
//! user from removing it). The other names carry ids of the time and process that made them.
//! So the prefix also carries the generation, which lies in the swarm's own directory (out of
//! other users' reach, [`crate::private`]): a name seen in `/dev/shm` while a swarm ran is of
//! no use for its next start, and one never seen cannot be guessed (one in 2³²).
//!
//! Every process of a swarm must use one generation. A process reads it (or draws it, if the
//! swarm has none) and makes its node while it holds a shared lock on the swarm's directory; the
//! last process out removes the generation, with the swarm's directory, only while it holds the
//! lock alone and finds no node. So no process can read a generation that is being removed, and
//! none is removed while a node of it lives or is being made.

use std::io::{ErrorKind, Read as _};
use std::os::fd::{AsFd as _, OwnedFd};
use std::os::unix::fs::{DirBuilderExt as _, MetadataExt as _};
use std::path::{Path, PathBuf};

use rustix::fs::{FlockOperation, Mode, OFlags};

use crate::error::{IpcError, Result};

/// The generation's file in the swarm's directory.
const FILE: &str = "generation";

/// A swarm's generation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Generation(u32);

impl Generation {
    /// How it appears in the swarm's prefix: 8 hex digits and `_`.
    pub fn tag(self) -> String {
        format!("{:08x}_", self.0)
    }
}

/// A lock on a swarm's directory, held while a node is made (shared) or while the swarm's
/// remains are removed (alone). Released when dropped.
#[derive(Debug)]
pub struct DirLock {
    _dir: OwnedFd,
}

fn private(what: &str, path: &Path, e: impl std::fmt::Display) -> IpcError {
    IpcError::Private(format!("cannot {what} {}: {e}", path.display()))
}

/// What asking for a lock on a swarm's directory gave.
#[derive(Debug)]
pub(crate) enum Locked {
    /// The lock.
    Held(DirLock),
    /// Another process holds it (asked for without waiting).
    Busy,
    /// The directory is not there (or was removed while the lock was awaited).
    Missing,
}

/// Opens `root` and locks it with `op`.
fn lock(root: &Path, op: FlockOperation) -> Result<Locked> {
    let dir = match rustix::fs::open(
        root,
        OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC | OFlags::NOFOLLOW,
        Mode::empty(),
    ) {
        Ok(fd) => fd,
        Err(rustix::io::Errno::NOENT) => return Ok(Locked::Missing),
        Err(e) => return Err(private("open", root, e)),
    };
    match rustix::fs::flock(&dir, op) {
        Ok(()) => {}
        Err(rustix::io::Errno::WOULDBLOCK) => return Ok(Locked::Busy),
        Err(e) => return Err(private("lock", root, e)),
    }
    let held = rustix::fs::fstat(dir.as_fd()).map_err(|e| private("look at", root, e))?;
    let now = std::fs::symlink_metadata(root).ok();
    Ok(
        if now.is_some_and(|m| m.ino() == held.st_ino && m.dev() == held.st_dev) {
            Locked::Held(DirLock { _dir: dir })
        } else {
            Locked::Missing
        },
    )
}

/// The generation in `root`, if it has one. A file there that is no generation is reported:
/// only a process of the swarm's own user can have written it.
pub(crate) fn read(root: &Path) -> Result<Option<Generation>> {
    let path = root.join(FILE);
    let mut text = String::new();
    match std::fs::File::open(&path) {
        Ok(f) => {
            // 9 bytes at most: a file grown by someone else is not read to its end.
            f.take(9)
                .read_to_string(&mut text)
                .map_err(|e| private("read", &path, e))?;
        }
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(private("read", &path, e)),
    }
    let word = (text.len() == 8)
        .then(|| u32::from_str_radix(&text, 16).ok())
        .flatten()
        .ok_or_else(|| {
            private(
                "use",
                &path,
                "it holds no swarm generation (8 hex digits); `swarm-world clean` of the swarm removes it",
            )
        })?;
    Ok(Some(Generation(word)))
}

/// A random word from the kernel.
fn draw() -> Result<u32> {
    let mut bytes = [0u8; 4];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .map_err(|e| private("read", Path::new("/dev/urandom"), e))?;
    Ok(u32::from_le_bytes(bytes))
}

/// Puts a new generation in `root`, unless another process put one there first (the first is
/// kept: it is written aside and linked in, so no process reads half of one); the one there now.
fn write_new(root: &Path) -> Result<Generation> {
    let word = draw()?;
    let aside = root.join(format!(".{FILE}.{}.{word:08x}", std::process::id()));
    std::fs::write(&aside, format!("{word:08x}")).map_err(|e| private("write", &aside, e))?;
    let linked = std::fs::hard_link(&aside, root.join(FILE));
    let _ = std::fs::remove_file(&aside);
    match linked {
        Ok(()) => Ok(Generation(word)),
        Err(e) if e.kind() == ErrorKind::AlreadyExists => {
            read(root)?.ok_or_else(|| private("read", &root.join(FILE), "it went as it was made"))
        }
        Err(e) => Err(private("make", &root.join(FILE), e)),
    }
}

/// The swarm's generation, drawn if it has none, with the shared lock that keeps it while the
/// caller makes its node. `root` (the swarm's directory) is made if it is not there.
pub(crate) fn enter(root: &Path) -> Result<(Generation, DirLock)> {
    // A few rounds: the last process of the swarm's previous run may remove the directory
    // between the `mkdir` and the lock.
    for _ in 0..64 {
        make(root)?;
        if let Locked::Held(held) = lock(root, FlockOperation::LockShared)? {
            let generation = match read(root)? {
                Some(g) => g,
                None => write_new(root)?,
            };
            return Ok((generation, held));
        }
    }
    Err(private(
        "keep",
        root,
        "it was removed again and again as it was made",
    ))
}

/// Makes the swarm's directory `root` (private to the user) if it is not there.
fn make(root: &Path) -> Result<()> {
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(root)
        .map_err(|e| private("make", root, e))
}

/// The lock on `root` alone, if no other process holds it now: whoever holds it is making a
/// node of the swarm, and then the swarm is not gone.
pub(crate) fn alone(root: &Path) -> Result<Locked> {
    lock(root, FlockOperation::NonBlockingLockExclusive)
}

/// [`alone`], with `root` made first if it is not there, so that nobody can make it (and a
/// node in it) unseen while the caller looks.
pub(crate) fn alone_made(root: &Path) -> Result<Locked> {
    make(root)?;
    alone(root)
}

/// Removes the generation of `root`, under [`alone`]'s lock: the next process of the swarm
/// draws a new one.
pub(crate) fn forget(root: &Path, _held: &DirLock) {
    let _ = std::fs::remove_file(root.join(FILE));
    // Files written aside by a process killed between its write and its link.
    if let Ok(entries) = std::fs::read_dir(root) {
        for e in entries.filter_map(std::result::Result::ok) {
            if e.file_name()
                .to_str()
                .is_some_and(|n| n.starts_with(&format!(".{FILE}.")))
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Where the generation of the swarm whose directory is `root` lies (for reports).
pub fn file_in(root: &Path) -> PathBuf {
    root.join(FILE)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("swarm-generation-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_generation_is_drawn_once_and_kept_until_forgotten() {
        let root = scratch("kept");
        let (first, held) = enter(&root).unwrap();
        let (again, also) = enter(&root).unwrap();
        assert_eq!(
            first, again,
            "two processes entering at once share one generation"
        );
        assert!(
            matches!(alone(&root).unwrap(), Locked::Busy),
            "removed while a node is made"
        );
        drop((held, also));
        let Locked::Held(lock) = alone(&root).unwrap() else {
            panic!("no lock alone once nobody enters");
        };
        forget(&root, &lock);
        drop(lock);
        assert_eq!(read(&root).unwrap(), None);
        let (next, _held) = enter(&root).unwrap();
        assert_ne!(
            next, first,
            "a new start draws a new generation (1 in 2^32 to fail)"
        );
        assert_eq!(next.tag().len(), 9);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_directory_removed_under_the_lock_is_made_again() {
        let root = scratch("removed");
        std::fs::create_dir_all(&root).unwrap();
        let Locked::Held(lock) = alone(&root).unwrap() else {
            panic!("no lock on a directory nobody uses");
        };
        std::fs::remove_dir(&root).unwrap();
        drop(lock);
        assert!(matches!(alone(&root).unwrap(), Locked::Missing));
        let (g, _held) = enter(&root).unwrap();
        assert_eq!(read(&root).unwrap(), Some(g));
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn what_is_no_generation_is_refused_in_one_line() {
        let root = scratch("junk");
        std::fs::create_dir_all(&root).unwrap();
        for junk in ["", "xyz", "0123456789", "0000000g"] {
            std::fs::write(root.join(FILE), junk).unwrap();
            let e = read(&root).unwrap_err().to_string();
            assert!(
                e.contains("no swarm generation") && !e.contains('\n'),
                "{junk:?}: {e}"
            );
        }
        std::fs::remove_dir_all(&root).unwrap();
    }
}
