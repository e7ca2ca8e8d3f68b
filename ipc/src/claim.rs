//! Claims on names that only one live process may hold at a time: the world of a swarm, the
//! agent of one robot id. A claim is a listening Unix socket in the swarm's directory, under
//! the user's own directory ([`crate::private`], mode 0700): binding it is one system call
//! whatever the size of the swarm (listing iceoryx2's nodes to find a namesake costs O(N) file
//! reads per process, O(N²) for a swarm that starts at once), no other user can make, take or
//! reach it, and whoever connects learns the holder's pid and uid from the kernel
//! (`SO_PEERCRED`), which the holder cannot forge. The holder checks the same of whoever
//! connects, and hands nothing to a process of another user.
//!
//! A socket file outlives a process killed outright. A connection to it is then refused, which
//! tells a dead claim from a live one; the next process to take the name, or `clean`, removes
//! it. Taking, giving up and removing happen under one lock of the user's directory (`flock`,
//! which the kernel drops with its holder), so two processes never both find a name dead and
//! both take it.

use std::io::{IoSlice, IoSliceMut};
use std::mem::MaybeUninit;
use std::os::fd::{AsFd as _, BorrowedFd, OwnedFd};
use std::os::unix::fs::DirBuilderExt as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rustix::io::Errno;
use rustix::net::sockopt::Timeout;
use rustix::net::{
    AddressFamily, RecvAncillaryBuffer, RecvAncillaryMessage, RecvFlags, SendAncillaryBuffer,
    SendAncillaryMessage, SendFlags, Shutdown, SocketAddrUnix, SocketFlags, SocketType, accept,
    bind, connect, listen, recvmsg, sendmsg, shutdown, socket_with, sockopt,
};

use crate::error::{IpcError, Result};
use crate::wire::service_names::SwarmName;

/// How long a connection to a holder may take: one that neither accepts nor refuses (a world
/// stopped by SIGSTOP, its queue full) is taken as holding the name.
const CONNECT_WAIT: Duration = Duration::from_secs(2);
/// How long the lock of the user's directory is waited for (it is held for a few system calls
/// at a time; a process stopped while holding it would hold it for good).
const LOCK_WAIT: Duration = Duration::from_secs(5);

/// Where a claim lives: a socket path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClaimName(PathBuf);

impl ClaimName {
    /// The name of swarm `swarm`'s world, in this process's domain.
    pub fn world(swarm: &SwarmName) -> Result<Self> {
        Ok(Self(claims_dir(swarm)?.join("world")))
    }

    /// The name of robot `id`'s agent in swarm `swarm`, in this process's domain.
    pub fn agent(swarm: &SwarmName, id: u32) -> Result<Self> {
        Ok(Self(claims_dir(swarm)?.join(format!("agent-{id}"))))
    }

    /// A name of its own in the user's directory (benches, tests): `group` becomes a directory
    /// of claims, as a swarm's is.
    pub fn other(group: &str, leaf: &str) -> Result<Self> {
        let dir = crate::private::dir().map_err(IpcError::Private)?;
        Ok(Self(dir.join(format!("x-{group}")).join(leaf)))
    }

    /// The socket's path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

/// Where the claims of swarm `swarm` lie: in its own directory.
pub(crate) fn claims_dir(swarm: &SwarmName) -> Result<PathBuf> {
    Ok(PathBuf::from(crate::domain::root_dir(swarm)?).join("claims"))
}

/// Why a name could not be taken.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refused {
    /// A live process holds it (its pid; 0 if it would not say).
    Held(u32),
    /// The claim could not be made at all (the user's directory, its lock, the socket).
    Failed(String),
}

/// The exclusive lock of the user's directory, held while names are taken, given up or swept.
struct DirLock(OwnedFd);

impl DirLock {
    fn acquire() -> std::result::Result<Self, String> {
        use rustix::fs::{FlockOperation, Mode, OFlags};
        let dir = crate::private::dir()?;
        let fd = rustix::fs::open(
            dir,
            OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC,
            Mode::empty(),
        )
        .map_err(|e| format!("cannot open {}: {e}", dir.display()))?;
        let started = Instant::now();
        loop {
            match rustix::fs::flock(&fd, FlockOperation::NonBlockingLockExclusive) {
                Ok(()) => return Ok(Self(fd)),
                Err(Errno::WOULDBLOCK | Errno::INTR) if started.elapsed() < LOCK_WAIT => {
                    std::thread::sleep(Duration::from_micros(50));
                }
                Err(e) => {
                    return Err(format!(
                        "cannot lock {} within {} s: {e} (a stopped process of yours may hold it)",
                        dir.display(),
                        LOCK_WAIT.as_secs()
                    ));
                }
            }
        }
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = rustix::fs::flock(&self.0, rustix::fs::FlockOperation::Unlock);
    }
}

/// A name this process holds until it drops the claim or exits. A thread accepts every
/// connection at once (that is how others ask whose the name is), so the listen queue never
/// fills and nobody who asks is kept waiting.
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
    socket: Arc<OwnedFd>,
    acceptor: Option<JoinHandle<()>>,
    refused: Arc<AtomicU64>,
}

fn unix_socket() -> std::io::Result<OwnedFd> {
    Ok(socket_with(
        AddressFamily::UNIX,
        SocketType::STREAM,
        SocketFlags::CLOEXEC,
        None,
    )?)
}

/// What a connection to a claim's path finds.
enum Probe {
    /// A live holder: its pid and uid.
    Live(u32, u32, OwnedFd),
    /// A file whose process is gone.
    Dead,
    /// No file.
    Absent,
}

fn probe(path: &Path) -> Probe {
    let Ok(addr) = SocketAddrUnix::new(path) else {
        return Probe::Absent;
    };
    let Ok(socket) = unix_socket() else {
        return Probe::Absent;
    };
    let _ = sockopt::set_socket_timeout(&socket, Timeout::Send, Some(CONNECT_WAIT));
    match connect(&socket, &addr) {
        Ok(()) => match sockopt::socket_peercred(&socket) {
            Ok(cred) => Probe::Live(
                u32::try_from(cred.pid.as_raw_nonzero().get()).unwrap_or(0),
                cred.uid.as_raw(),
                socket,
            ),
            Err(_) => Probe::Live(0, u32::MAX, socket),
        },
        Err(Errno::CONNREFUSED) => Probe::Dead,
        Err(Errno::NOENT | Errno::NOTDIR) => Probe::Absent,
        // Neither accepted nor refused in time: someone holds it and does not answer.
        Err(_) => Probe::Live(0, u32::MAX, socket),
    }
}

fn my_uid() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// How long the world and an agent ask again for a name a live process holds before they are
/// refused.
pub const HELD_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// Binds and listens on the socket of the name at `path`, unless a live process holds it (one
/// that died is cleared away first), under the directory's lock.
fn bind_name(path: &Path) -> std::result::Result<OwnedFd, Refused> {
    let addr = SocketAddrUnix::new(path)
        .map_err(|e| Refused::Failed(format!("{}: {e}", path.display())))?;
    let _lock = DirLock::acquire().map_err(Refused::Failed)?;
    if let Some(dir) = path.parent() {
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(|e| Refused::Failed(format!("cannot make {}: {e}", dir.display())))?;
    }
    match probe(path) {
        Probe::Live(pid, _, _) => return Err(Refused::Held(pid)),
        Probe::Dead => {
            let _ = std::fs::remove_file(path);
        }
        Probe::Absent => {}
    }
    let socket = unix_socket().map_err(|e| Refused::Failed(e.to_string()))?;
    bind(&socket, &addr).map_err(|e| match e {
        Errno::ADDRINUSE => Refused::Held(0),
        e => Refused::Failed(format!("cannot bind {}: {e}", path.display())),
    })?;
    listen(&socket, 128).map_err(|e| Refused::Failed(e.to_string()))?;
    Ok(socket)
}

/// Refusals are printed, but no more than this many: a process that knocks in a loop must not
/// fill the holder's log.
const REFUSALS_SHOWN: u64 = 5;

impl Claim {
    /// Takes `name`.
    pub fn take(name: &ClaimName) -> std::result::Result<Self, Refused> {
        Self::take_serving(name, None)
    }

    /// Takes `name` and hands `serve` (a duplicate of it, by `SCM_RIGHTS`) to every process of
    /// this user that connects: the world hands out its doorbell so, and only the process that
    /// holds the name can.
    pub fn take_serving(
        name: &ClaimName,
        serve: Option<OwnedFd>,
    ) -> std::result::Result<Self, Refused> {
        Self::take_within(name, serve, std::time::Duration::ZERO)
    }

    /// [`Self::take_serving`], asking again every 10 ms for as long as `grace` while a live
    /// process holds the name: a process killed a moment ago holds its name until the kernel
    /// has closed its files, which on a busy machine took longer than a restart did. The world
    /// and an agent take their names so ([`HELD_GRACE`]); a question (is a world running?) or a
    /// bridge claiming for another host's robots takes its answer at once.
    pub fn take_within(
        name: &ClaimName,
        serve: Option<OwnedFd>,
        grace: std::time::Duration,
    ) -> std::result::Result<Self, Refused> {
        let path = name.0.clone();
        let asked = std::time::Instant::now();
        let socket = loop {
            match bind_name(&path) {
                Err(Refused::Held(_)) if asked.elapsed() < grace => {
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                other => break other?,
            }
        };
        let socket = Arc::new(socket);
        let listener = Arc::clone(&socket);
        let refused = Arc::new(AtomicU64::new(0));
        let count = Arc::clone(&refused);
        let shown = path.display().to_string();
        let acceptor = std::thread::Builder::new()
            .name("swarm-claim".into())
            .spawn(move || {
                let me = my_uid();
                while let Ok(peer) = accept(&*listener) {
                    match sockopt::socket_peercred(&peer) {
                        Ok(cred) if cred.uid.as_raw() == me => {
                            if let Some(fd) = &serve {
                                hand_over(&peer, fd.as_fd());
                            }
                        }
                        cred => {
                            let n = count.fetch_add(1, Ordering::Relaxed) + 1;
                            if n <= REFUSALS_SHOWN {
                                let who = cred.map_or_else(
                                    |e| format!("a process the kernel would not name ({e})"),
                                    |c| format!("process {} of uid {}", c.pid.as_raw_nonzero(), c.uid.as_raw()),
                                );
                                swarm_common::eline!(
                                    "{}: refused {who} at {shown}: only uid {me} may join this swarm{}",
                                    process_name(),
                                    if n == REFUSALS_SHOWN { " (further refusals are counted, not shown)" } else { "" }
                                );
                            }
                        }
                    }
                }
            })
            .map_err(|e| Refused::Failed(e.to_string()))?;
        Ok(Self {
            path,
            socket,
            acceptor: Some(acceptor),
            refused,
        })
    }

    /// How many processes of other users knocked and were sent away.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }
}

fn process_name() -> String {
    std::env::args()
        .next()
        .as_deref()
        .map(Path::new)
        .and_then(Path::file_name)
        .map_or_else(|| "swarm".to_owned(), |n| n.to_string_lossy().into_owned())
}

impl Drop for Claim {
    /// Removes the socket's file first (under the lock: a process that found this claim dead
    /// may have taken the name anew by the time the file would go), then wakes the acceptor (a
    /// shut-down listener fails its `accept`) and waits for it, so the name is free when the
    /// claim is gone.
    fn drop(&mut self) {
        if let Ok(_lock) = DirLock::acquire() {
            let _ = std::fs::remove_file(&self.path);
            // Only if it is empty: the last claim of a swarm out takes the directory along, and
            // the swarm's own directory when nothing else is in it (a bridge gives up the
            // names of its far robots after its node is gone, so the last-out clean-up of the
            // node found the claims still there).
            if let Some(dir) = self.path.parent()
                && std::fs::remove_dir(dir).is_ok()
                && let Some(swarm_dir) = dir.parent()
                && crate::private::dir().is_ok_and(|p| p != swarm_dir)
            {
                let _ = std::fs::remove_dir(swarm_dir);
            }
        }
        let _ = shutdown(&*self.socket, Shutdown::Both);
        if let Some(a) = self.acceptor.take() {
            let _ = a.join();
        }
    }
}

/// Sends `fd` to `peer` without waiting: a peer that only asked whose the name is has hung up
/// already, and must not cost the holder a `SIGPIPE` or a blocked acceptor.
fn hand_over(peer: &OwnedFd, fd: BorrowedFd<'_>) {
    let fds = [fd];
    let mut space = [MaybeUninit::uninit(); rustix::cmsg_space!(ScmRights(1))];
    let mut control = SendAncillaryBuffer::new(&mut space);
    if control.push(SendAncillaryMessage::ScmRights(&fds)) {
        let _ = sendmsg(
            peer,
            &[IoSlice::new(b"d")],
            &mut control,
            SendFlags::NOSIGNAL | SendFlags::DONTWAIT,
        );
    }
}

/// The pid of the live process of this user that holds `name` and what it hands out (see
/// [`Claim::take_serving`]), if one holds it and hands something out within `wait`.
pub fn fetch(name: &ClaimName, wait: Duration) -> Option<(u32, OwnedFd)> {
    let Probe::Live(pid, uid, socket) = probe(&name.0) else {
        return None;
    };
    if uid != my_uid() || pid == 0 {
        return None;
    }
    sockopt::set_socket_timeout(&socket, Timeout::Recv, Some(wait)).ok()?;
    let mut byte = [0u8; 1];
    let mut space = [MaybeUninit::uninit(); rustix::cmsg_space!(ScmRights(1))];
    let mut control = RecvAncillaryBuffer::new(&mut space);
    recvmsg(
        &socket,
        &mut [IoSliceMut::new(&mut byte)],
        &mut control,
        RecvFlags::CMSG_CLOEXEC,
    )
    .ok()?;
    control.drain().find_map(|m| match m {
        RecvAncillaryMessage::ScmRights(mut fds) => fds.next().map(|fd| (pid, fd)),
        _ => None,
    })
}

/// The pid of the live process that holds `name`, if one does (0 if it does not answer).
pub fn holder(name: &ClaimName) -> Option<u32> {
    match probe(&name.0) {
        Probe::Live(pid, _, _) => Some(pid),
        Probe::Dead | Probe::Absent => None,
    }
}

/// Whether a live process holds any claim in `dir`.
pub(crate) fn any_live(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.filter_map(std::result::Result::ok).any(|entry| {
            entry.file_type().is_ok_and(|t| !t.is_dir())
                && matches!(probe(&entry.path()), Probe::Live(..))
        })
    })
}

/// Removes the files of dead claims in `dir` and `dir` itself once it is empty; live claims
/// stay. What was removed, by file name.
pub(crate) fn sweep(dir: &Path) -> Vec<String> {
    let Ok(_lock) = DirLock::acquire() else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.filter_map(std::result::Result::ok) {
            let path = entry.path();
            let dead =
                entry.file_type().is_ok_and(|t| !t.is_dir()) && matches!(probe(&path), Probe::Dead);
            if dead && std::fs::remove_file(&path).is_ok() {
                removed.push(entry.file_name().to_string_lossy().into_owned());
            }
        }
    }
    let _ = std::fs::remove_dir(dir);
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A name of its own directory: tests run at once, and one test's claims must not keep
    /// another's directory from going.
    fn name(leaf: &str) -> ClaimName {
        in_group(leaf, leaf)
    }

    fn in_group(group: &str, leaf: &str) -> ClaimName {
        ClaimName::other(&format!("test-{}-{group}", std::process::id()), leaf).unwrap()
    }

    #[test]
    fn a_name_is_held_once_and_freed_with_its_claim() {
        let name = name("claim");
        assert_eq!(holder(&name), None);
        let claim = Claim::take(&name).unwrap();
        assert_eq!(holder(&name), Some(std::process::id()));
        assert_eq!(
            Claim::take(&name).unwrap_err(),
            Refused::Held(std::process::id())
        );
        drop(claim);
        assert_eq!(holder(&name), None);
        assert!(!name.path().exists(), "a claim given up leaves no file");
        assert!(Claim::take(&name).is_ok());
    }

    #[test]
    fn the_holder_hands_out_what_it_serves() {
        let name = name("serve");
        let served = rustix::fs::memfd_create("served", rustix::fs::MemfdFlags::CLOEXEC).unwrap();
        rustix::fs::ftruncate(&served, 123).unwrap();
        let _claim = Claim::take_serving(&name, Some(served)).unwrap();
        // Asking whose the name is, and leaving, does not disturb the holder.
        assert_eq!(holder(&name), Some(std::process::id()));
        let (pid, fd) = fetch(&name, Duration::from_secs(10)).unwrap();
        assert_eq!(pid, std::process::id());
        assert_eq!(rustix::fs::fstat(&fd).unwrap().st_size, 123);
        let plain = self::name("plain");
        let _other = Claim::take(&plain).unwrap();
        assert!(fetch(&plain, Duration::from_millis(200)).is_none());
    }

    #[test]
    fn many_askers_never_fill_the_queue() {
        let name = name("askers");
        let _claim = Claim::take(&name).unwrap();
        for _ in 0..500 {
            assert_eq!(holder(&name), Some(std::process::id()));
        }
    }

    #[test]
    fn a_dead_claims_file_is_taken_over_and_swept() {
        let name = name("dead");
        // A socket bound and closed without listening: what a process killed outright leaves.
        std::fs::create_dir_all(name.path().parent().unwrap()).unwrap();
        let orphan = unix_socket().unwrap();
        bind(&orphan, &SocketAddrUnix::new(name.path()).unwrap()).unwrap();
        drop(orphan);
        assert!(name.path().exists());
        assert_eq!(holder(&name), None, "a dead claim holds nothing");
        let claim = Claim::take(&name).unwrap();
        assert_eq!(holder(&name), Some(std::process::id()));
        // A sweep leaves the live claim alone.
        let dir = name.path().parent().unwrap().to_owned();
        assert!(sweep(&dir).is_empty());
        assert_eq!(holder(&name), Some(std::process::id()));
        // …and removes a dead one and the empty directory.
        let other = in_group("dead", "dead-too");
        let orphan = unix_socket().unwrap();
        bind(&orphan, &SocketAddrUnix::new(other.path()).unwrap()).unwrap();
        drop(orphan);
        assert_eq!(sweep(&dir), ["dead-too"]);
        drop(claim);
        assert!(
            !dir.exists(),
            "the last claim out takes its directory along"
        );
    }
}
