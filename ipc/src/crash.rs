//! Damaged shared memory under a running process, said in one line. A process of the same user
//! can damage a live swarm's files in `/dev/shm`: a file cut short makes the next access to it
//! a SIGBUS, and junk in iceoryx2's own structures makes iceoryx2 panic on an index out of
//! range or fault on a wild pointer. By default each ends the process with a bare "Bus error"
//! or "Segmentation fault", or a panic and its backtrace, and leaves the monitor's terminal in
//! raw mode. Here each ends with one line on stderr and exit code 1, with the terminal as it
//! was.
//!
//! What is not shared memory keeps its own report: Rust's handler runs first and still tells a
//! stack overflow (the guard page) from any other fault, and a panic anywhere but inside
//! iceoryx2 is a bug, reported by the default hook with its backtrace.

#![allow(unsafe_code)] // a signal handler, and the raw descriptors it writes to

use std::os::fd::BorrowedFd;
use std::sync::OnceLock;

static BUS_LINE: OnceLock<Vec<u8>> = OnceLock::new();
static SEGV_LINE: OnceLock<Vec<u8>> = OnceLock::new();
static TERMINAL: OnceLock<rustix::termios::Termios> = OnceLock::new();

/// What removes a damaged swarm's files.
const HEAL: &str =
    "`swarm-world clean --swarm NAME` removes the swarm's files once the swarm has stopped";

/// From now on, a SIGBUS, a SIGSEGV or a panic inside iceoryx2 ends `program` with one line.
pub(crate) fn contain(program: &'static str) {
    let bus = format!(
        "{program}: a shared-memory file of the swarm was cut short while this process used it (SIGBUS), so it stops here; another process of this user damaged the swarm's files ({HEAL})\n"
    );
    let segv = format!(
        "{program}: a segmentation fault (SIGSEGV): the swarm's shared memory is damaged, most likely by another process of this user ({HEAL}), or this is a bug\n"
    );
    if BUS_LINE.set(bus.into_bytes()).is_err() || SEGV_LINE.set(segv.into_bytes()).is_err() {
        return;
    }
    // SAFETY: the actions only write to descriptors, reset the terminal and exit, each an
    // async-signal-safe system call; they never return to the instruction that faulted. Rust's
    // own handler, which signal-hook runs first, has handled a stack overflow by then.
    unsafe {
        let _ = signal_hook::low_level::register(signal_hook::consts::SIGBUS, || {
            end(&BUS_LINE);
        });
        let _ = signal_hook_registry::register_unchecked(signal_hook::consts::SIGSEGV, |_| {
            end(&SEGV_LINE);
        });
    }
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let Some(at) = info.location().filter(|l| l.file().contains("iceoryx2")) else {
            return default(info);
        };
        let what = swarm_common::usage::panic_text(info.payload());
        // From the crate on: where cargo keeps its sources says nothing.
        let file = at.file();
        let file = file.find("iceoryx2").map_or(file, |i| &file[i..]);
        let line = format!(
            "{program}: iceoryx2 failed on the swarm's shared memory, which is damaged ({}, at {file}:{}), most likely by another process of this user ({HEAL})\n",
            swarm_common::usage::one_line(what),
            at.line()
        );
        // The terminal first: leaving the alternate screen moves the cursor back to where it
        // was entered, over whatever was written after.
        restore_terminal();
        // In one write: the swarm's processes share a standard error, and a line written in
        // pieces comes out interleaved with the others'.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
        std::process::exit(1);
    }));
}

/// Remembers the terminal's settings as they are now, for a crash to put back: call it before
/// the terminal is put in raw mode.
pub fn keep_terminal() {
    if let Ok(t) = rustix::termios::tcgetattr(std::io::stdout()) {
        let _ = TERMINAL.set(t);
    }
}

/// Puts the terminal back as [`keep_terminal`] found it, if it was kept.
fn restore_terminal() {
    // SAFETY: 1 is this process's standard output for its whole life.
    let out = unsafe { BorrowedFd::borrow_raw(1) };
    if let Some(saved) = TERMINAL.get() {
        // Out of the alternate screen, the cursor back, cooked mode back.
        let _ = rustix::io::write(out, b"\x1b[?1049l\x1b[?25h\r\n");
        let _ = rustix::termios::tcsetattr(out, rustix::termios::OptionalActions::Now, saved);
    }
}

/// Ends the process from a signal handler with `line`.
fn end(line: &OnceLock<Vec<u8>>) {
    restore_terminal();
    // SAFETY: 2 is this process's standard error for its whole life.
    let err = unsafe { BorrowedFd::borrow_raw(2) };
    if let Some(line) = line.get() {
        let _ = rustix::io::write(err, line);
    }
    signal_hook::low_level::exit(1);
}
