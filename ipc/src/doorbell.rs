//! The world's doorbell: the lockstep's wake-ups, with as few system calls as a tick allows.
//!
//! iceoryx2 wakes a listener through a Unix datagram socket of its own, so a tick notified on
//! an event service cost the world one `sendto` per agent, in series, every agent about eight
//! system calls to wait for it, and every `done` a `sendto`, a `recvfrom` and, as often as not,
//! a wake-up of the world. The doorbell is a few pages of memory the world shares with its
//! agents:
//!
//! - *down*: a ring count the world bumps after it publishes a tick (or an admission, or a
//!   stop), a futex on it that wakes every sleeping agent in one `FUTEX_WAKE`, and a hint of how
//!   long an agent should first spin (yielding its CPU) before it sleeps, so that back-to-back
//!   ticks do not pay a sleep and a wake-up per robot;
//! - *up*: one signal count per robot, which an agent bumps after its pose is out (the `done`),
//!   and the count of answers the world still expects this tick: only the last answer (or a
//!   signal that answers no tick, a join) wakes the world, which then reads every count at once.
//!
//! The page carries no data: ticks and poses still travel on iceoryx2, and a signal counts only
//! with its pose (the world takes back a `done` whose pose is missing). A forged ring or signal
//! costs a look, as a forged iceoryx2 event did. Every word of the page can be overwritten by
//! any process of the swarm's user, so none is trusted to say whether a wake-up is needed:
//! every ring and every last answer makes its `FUTEX_WAKE` (a fraction of a microsecond when no
//! one sleeps). Counting the sleepers saved that call, but a count zeroed while processes slept
//! made every later wake-up miss them, and one that wrapped did so for the rest of the run. The
//! expected-answers count is set afresh every tick and the world never waits on it for longer
//! than its liveness poll, so overwriting it costs that while it lasts and nothing after. The page is a sealed `memfd` (it cannot shrink
//! under a process that mapped it), handed to whoever connects to the world's name (see
//! [`crate::claim`]), so it needs no file and leaves none.

// The one place the project maps memory itself; every unsafe block says why it is sound.
#![allow(unsafe_code)]

use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering::SeqCst};
use std::time::{Duration, Instant};

use rustix::fs::{MemfdFlags, SealFlags};
use rustix::mm::{MapFlags, ProtFlags};
use rustix::thread::futex;

use swarm_common::model::id::RobotId;
use swarm_common::run::config::MAX_PROCESS_ROBOTS;

use crate::wire::service_names::SwarmName;

const MAGIC: u64 = u64::from_le_bytes(*b"swarmbel");
/// The mapping's length: the page, in whole pages.
const LEN: usize = std::mem::size_of::<Page>().div_ceil(4096) * 4096;
/// How long the world's acceptor may take to hand its doorbell over (it is one thread doing
/// nothing else, but on a loaded machine it waits for a CPU like everyone).
const HANDOVER_WAIT: Duration = Duration::from_secs(5);

/// The longest spin a world may ask of its agents: past this, sleeping is cheaper.
pub const MAX_SPIN: Duration = Duration::from_millis(1);

/// What the page holds. Only atomics: every process may touch it at any time.
#[repr(C)]
struct Page {
    magic: AtomicU64,
    /// Bumped on every ring; agents wait for it to change.
    ring: AtomicU32,
    /// How long a waiter spins before it sleeps, in nanoseconds (the world's hint).
    spin_ns: AtomicU32,
    /// Answers the world still expects this tick; the agent that takes it to zero wakes the
    /// world, so the world sleeps through the other answers instead of waking for each.
    pending: AtomicU32,
    /// The world's wake word: bumped by the last answer and by every other signal.
    up: AtomicU32,
    /// Each robot's signal count (index: id − 1).
    signals: [AtomicU32; MAX_PROCESS_ROBOTS],
}

/// A mapping of a doorbell page.
pub struct Doorbell {
    page: NonNull<Page>,
    fd: OwnedFd,
}

// SAFETY: the page holds only atomics, which any thread may use through a shared reference,
// and the mapping lives until `drop`, which needs `&mut self`.
unsafe impl Send for Doorbell {}
// SAFETY: as above.
unsafe impl Sync for Doorbell {}

impl Doorbell {
    /// A new doorbell (the world's).
    pub fn create() -> std::io::Result<Self> {
        let fd = rustix::fs::memfd_create(
            "swarm-doorbell",
            MemfdFlags::CLOEXEC | MemfdFlags::ALLOW_SEALING,
        )?;
        rustix::fs::ftruncate(&fd, LEN as u64)?;
        rustix::fs::fcntl_add_seals(&fd, SealFlags::SHRINK | SealFlags::GROW | SealFlags::SEAL)?;
        let bell = Self::map(fd)?;
        bell.page().magic.store(MAGIC, SeqCst);
        Ok(bell)
    }

    /// Maps a doorbell another process handed over, refusing anything that is not one: a page
    /// that could shrink would fault the process that reads it.
    pub fn open(fd: OwnedFd) -> std::io::Result<Self> {
        let bad =
            |what: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, what.to_owned());
        let seals = rustix::fs::fcntl_get_seals(&fd)?;
        if !seals.contains(SealFlags::SHRINK | SealFlags::SEAL) {
            return Err(bad("the doorbell is not sealed"));
        }
        if usize::try_from(rustix::fs::fstat(&fd)?.st_size).ok() != Some(LEN) {
            return Err(bad("the doorbell has the wrong size"));
        }
        let bell = Self::map(fd)?;
        if bell.page().magic.load(SeqCst) != MAGIC {
            return Err(bad("the doorbell's page is not a doorbell"));
        }
        Ok(bell)
    }

    fn map(fd: OwnedFd) -> std::io::Result<Self> {
        // SAFETY: a fresh shared mapping of a file of `LEN` bytes that is sealed against
        // shrinking (checked or done by the callers), at an address the kernel chooses; nothing
        // else in this process refers to it.
        let ptr = unsafe {
            rustix::mm::mmap(
                std::ptr::null_mut(),
                LEN,
                ProtFlags::READ | ProtFlags::WRITE,
                MapFlags::SHARED,
                &fd,
                0,
            )?
        };
        let page = NonNull::new(ptr.cast::<Page>()).ok_or(std::io::ErrorKind::InvalidData)?;
        Ok(Self { page, fd })
    }

    fn page(&self) -> &Page {
        // SAFETY: the mapping is page-aligned, `LEN` bytes long and lives as long as `self`;
        // `Page` is a few atomics, valid for any bit pattern (zero-filled at first).
        unsafe { self.page.as_ref() }
    }

    /// The doorbell of swarm `swarm`'s world (in this process's domain) and the pid of the
    /// process the kernel says handed it over, or why not.
    pub fn of_world(swarm: &SwarmName) -> std::io::Result<(u32, Self)> {
        let name = crate::claim::ClaimName::world(swarm)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::NotFound, e.to_string()))?;
        let (pid, fd) = crate::claim::fetch(&name, HANDOVER_WAIT).ok_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("the world of swarm '{swarm}' handed over no doorbell"),
            )
        })?;
        Ok((pid, Self::open(fd)?))
    }

    /// The file descriptor to hand to another process.
    pub fn fd(&self) -> BorrowedFd<'_> {
        self.fd.as_fd()
    }

    /// Wakes every waiter: spinners see the count change, sleepers get one `FUTEX_WAKE`.
    pub fn ring(&self) {
        let page = self.page();
        page.ring.fetch_add(1, SeqCst);
        // i32::MAX: the kernel reads the count as an int, and -1 would wake one.
        let _ = futex::wake(&page.ring, futex::Flags::empty(), i32::MAX.unsigned_abs());
    }

    /// The ring count now: wait for it to change after looking for what the world sent.
    pub fn seen(&self) -> u32 {
        self.page().ring.load(SeqCst)
    }

    /// Asks waiters to spin this long before they sleep (zero: sleep at once).
    pub fn set_spin(&self, spin: Duration) {
        let ns = u32::try_from(spin.min(MAX_SPIN).as_nanos()).unwrap_or(u32::MAX);
        self.page()
            .spin_ns
            .store(ns, std::sync::atomic::Ordering::Relaxed);
    }

    /// Waits until the ring count is no longer `seen` or `timeout` passes; `true` if it rang.
    /// A signal ends the wait early, as a spurious wake-up.
    pub fn wait(&self, seen: u32, timeout: Duration) -> bool {
        let page = self.page();
        let spin = Duration::from_nanos(u64::from(
            page.spin_ns.load(std::sync::atomic::Ordering::Relaxed),
        ));
        wait_on(&page.ring, seen, spin, timeout)
    }

    /// Says the world expects `n` answers to the tick it is about to ring for.
    pub fn expect(&self, n: u32) {
        self.page().pending.store(n, SeqCst);
    }

    /// Robot `id` signals (its `done`: its pose is out); `answer`: the signal answers a tick,
    /// and only the last answer of a tick wakes the world. Call it after the pose is sent.
    pub fn signal(&self, id: RobotId, answer: bool) {
        let page = self.page();
        let Some(count) = page.signals.get(id.index()) else {
            return;
        };
        count.fetch_add(1, SeqCst);
        // Never below zero: a stray answer (a forged one, or one the world did not count)
        // must not make the count wrap; it wakes the world, which looks and sleeps again.
        let wake = !answer
            || matches!(
                page.pending
                    .fetch_update(SeqCst, SeqCst, |p| p.checked_sub(1)),
                Ok(1) | Err(_)
            );
        if wake {
            page.up.fetch_add(1, SeqCst);
            let _ = futex::wake(&page.up, futex::Flags::empty(), 1);
        }
    }

    /// The world's wake word now: wait for it to change after reading the signals.
    pub fn up(&self) -> u32 {
        self.page().up.load(SeqCst)
    }

    /// Calls `on` with every robot among the first `seen.len()` whose signal count moved since
    /// `seen` (which is updated).
    pub fn take_signals(&self, seen: &mut [u32], mut on: impl FnMut(RobotId)) {
        let page = self.page();
        for (i, (last, count)) in seen.iter_mut().zip(&page.signals).enumerate() {
            let now = count.load(SeqCst);
            if now != *last {
                *last = now;
                if let Some(id) = u32::try_from(i + 1).ok().and_then(RobotId::new) {
                    on(id);
                }
            }
        }
    }

    /// Waits (the world) until the wake word is no longer `seen` or `timeout` passes.
    pub fn wait_up(&self, seen: u32, timeout: Duration) -> bool {
        let page = self.page();
        wait_on(&page.up, seen, Duration::ZERO, timeout)
    }
}

/// Waits until `word` is no longer `seen` or `timeout` passes, spinning (yielding the CPU) for
/// up to `spin` first. `true` if the word changed.
fn wait_on(word: &AtomicU32, seen: u32, spin: Duration, timeout: Duration) -> bool {
    if word.load(SeqCst) != seen {
        return true;
    }
    let started = Instant::now();
    let spin = spin.min(MAX_SPIN).min(timeout);
    // Yielding, not busy-waiting: on two cores with a hundred robots, the CPU is better spent
    // on the robot that has not answered yet. The clock is read every few yields (reading it
    // at each was a twentieth of an agent's time at 64 robots).
    let mut turns = 0u32;
    while !spin.is_zero() && (!turns.is_multiple_of(8) || started.elapsed() < spin) {
        std::thread::yield_now();
        turns = turns.wrapping_add(1);
        if word.load(SeqCst) != seen {
            return true;
        }
    }
    let left = timeout.saturating_sub(started.elapsed());
    // The kernel compares the word with `seen` as it queues the sleeper: a change before that
    // ends the wait at once, and a waker after it finds the sleeper queued.
    if !left.is_zero() {
        let ts = futex::Timespec {
            tv_sec: i64::try_from(left.as_secs()).unwrap_or(i64::MAX),
            tv_nsec: i64::from(left.subsec_nanos()),
        };
        // EAGAIN (it changed meanwhile), ETIMEDOUT and EINTR all end the wait alike.
        let _ = futex::wait(word, futex::Flags::empty(), seen, Some(&ts));
    }
    word.load(SeqCst) != seen
}

impl Drop for Doorbell {
    fn drop(&mut self) {
        // SAFETY: unmaps exactly the mapping `map` made; `&mut self` means no reference into
        // the page is alive.
        let _ = unsafe { rustix::mm::munmap(self.page.as_ptr().cast(), LEN) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ring_wakes_a_sleeper_in_another_mapping() {
        let world = Doorbell::create().unwrap();
        let agent = Doorbell::open(world.fd().try_clone_to_owned().unwrap()).unwrap();
        let (world, agent) = (&world, &agent);
        let seen = agent.seen();
        assert!(!agent.wait(seen, Duration::from_millis(5)), "nothing rang");
        std::thread::scope(|s| {
            let waiter = asleep(s, move || agent.wait(seen, Duration::from_secs(20)));
            world.ring();
            assert!(waiter.join().unwrap());
        });
        assert_ne!(agent.seen(), seen);
    }

    /// Runs `wait` on a thread of `s` and returns once that thread sleeps (after a spin of at
    /// most a millisecond, however large the hint).
    fn asleep<'s, 'e, T: Send + 's>(
        s: &'s std::thread::Scope<'s, 'e>,
        wait: impl FnOnce() -> T + Send + 's,
    ) -> std::thread::ScopedJoinHandle<'s, T> {
        let (tx, rx) = std::sync::mpsc::channel();
        let waiter = s.spawn(move || {
            tx.send(rustix::thread::gettid().as_raw_nonzero().get())
                .unwrap();
            wait()
        });
        await_sleep(rx.recv().unwrap());
        waiter
    }

    /// Polls until thread `tid` of this process sleeps (state S in its `stat`).
    fn await_sleep(tid: i32) {
        let deadline = Instant::now() + Duration::from_secs(20);
        let path = format!("/proc/self/task/{tid}/stat");
        loop {
            let stat = std::fs::read_to_string(&path).unwrap_or_default();
            let state = stat.rsplit(") ").next().and_then(|r| r.chars().next());
            if state == Some('S') {
                return;
            }
            assert!(Instant::now() < deadline, "thread {tid} never slept");
            std::thread::yield_now();
        }
    }

    #[test]
    fn sleepers_are_woken_whatever_another_process_wrote_on_the_page() {
        let world = Doorbell::create().unwrap();
        let agent = Doorbell::open(world.fd().try_clone_to_owned().unwrap()).unwrap();
        let (world, agent) = (&world, &agent);
        for round in 0..3u32 {
            // What a tamperer of the swarm's user can write: any value in every word.
            let junk = [0, u32::MAX, 0x8000_0000][round as usize];
            let page = agent.page();
            page.spin_ns.store(junk, SeqCst);
            page.pending.store(junk, SeqCst);
            let seen = agent.seen();
            std::thread::scope(|s| {
                let waiter = asleep(s, move || agent.wait(seen, Duration::from_secs(20)));
                world.ring();
                assert!(waiter.join().unwrap(), "round {round}: the ring was missed");
            });
            // The world is woken by an answer whatever the count of expected answers said,
            // once it sets the count afresh.
            world.expect(1);
            let up = world.up();
            std::thread::scope(|s| {
                let waiter = asleep(s, move || world.wait_up(up, Duration::from_secs(20)));
                agent.signal(id(1), true);
                assert!(
                    waiter.join().unwrap(),
                    "round {round}: the answer was missed"
                );
            });
        }
    }

    #[test]
    fn a_spinning_waiter_sees_the_ring_without_sleeping() {
        let bell = Doorbell::create().unwrap();
        bell.set_spin(MAX_SPIN);
        let seen = bell.seen();
        bell.ring();
        assert!(bell.wait(seen, Duration::from_secs(1)));
    }

    fn id(i: u32) -> RobotId {
        RobotId::new(i).unwrap()
    }

    #[test]
    fn only_the_last_answer_and_other_signals_wake_the_world() {
        let world = Doorbell::create().unwrap();
        let agent = Doorbell::open(world.fd().try_clone_to_owned().unwrap()).unwrap();
        let mut seen = vec![0; 4];
        world.expect(3);
        let up = world.up();
        agent.signal(id(1), true);
        agent.signal(id(3), true);
        assert_eq!(
            world.up(),
            up,
            "answers before the last one let the world sleep"
        );
        let mut got = Vec::new();
        world.take_signals(&mut seen, |i| got.push(i.get()));
        assert_eq!(got, [1, 3]);
        std::thread::scope(|s| {
            let waiter = s.spawn(|| world.wait_up(up, Duration::from_secs(20)));
            agent.signal(id(2), true);
            assert!(waiter.join().unwrap(), "the last answer wakes the world");
        });
        got.clear();
        world.take_signals(&mut seen, |i| got.push(i.get()));
        assert_eq!(got, [2]);
        // A stray answer (none pending) and a join wake it too; the count stays at zero.
        let up = world.up();
        agent.signal(id(4), true);
        assert_ne!(world.up(), up);
        let up = world.up();
        agent.signal(id(4), false);
        assert_ne!(world.up(), up);
        assert_eq!(world.page().pending.load(SeqCst), 0);
        got.clear();
        world.take_signals(&mut seen, |i| got.push(i.get()));
        assert_eq!(
            got,
            [4],
            "two signals of one robot read as one, as an event did"
        );
    }

    #[test]
    fn what_is_not_a_sealed_doorbell_is_refused() {
        let plain = rustix::fs::memfd_create("x", MemfdFlags::CLOEXEC).unwrap();
        rustix::fs::ftruncate(&plain, LEN as u64).unwrap();
        assert!(Doorbell::open(plain).is_err());
        let sealed =
            rustix::fs::memfd_create("y", MemfdFlags::CLOEXEC | MemfdFlags::ALLOW_SEALING).unwrap();
        rustix::fs::ftruncate(&sealed, LEN as u64).unwrap();
        rustix::fs::fcntl_add_seals(&sealed, SealFlags::SHRINK | SealFlags::SEAL).unwrap();
        // Sealed and sized, but zero-filled: no magic.
        assert!(Doorbell::open(sealed).is_err());
    }
}
