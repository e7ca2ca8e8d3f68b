//! A segment cut short under a running process, said in one line. A file in `/dev/shm` that a
//! process of the same user truncates while the swarm maps it makes the next access to it a
//! SIGBUS, inside iceoryx2 or in our own reads; by default that ends the process with a bare
//! "Bus error" and, for the monitor, a terminal left in raw mode. Here it ends with one line
//! on stderr, exit code 1, and the terminal as it was.
//!
//! Only SIGBUS is taken: in these programs it comes from a mapping whose file shrank, and
//! nothing else. A SIGSEGV is left to Rust's own handler, which tells a stack overflow from
//! other faults.

#![allow(unsafe_code)] // a signal handler, and the raw descriptors it writes to

use std::os::fd::BorrowedFd;
use std::sync::OnceLock;

static LINE: OnceLock<Vec<u8>> = OnceLock::new();
static TERMINAL: OnceLock<rustix::termios::Termios> = OnceLock::new();

/// From now on, a SIGBUS ends `program` with one line instead of a bare "Bus error".
pub(crate) fn contain(program: &'static str) {
    let line = format!(
        "{program}: a shared-memory file of the swarm was cut short while this process used it (SIGBUS), so it stops here; another process of this user damaged the swarm's files (`swarm-world clean --swarm NAME` removes them once the swarm has stopped)\n"
    );
    if LINE.set(line.into_bytes()).is_err() {
        return;
    }
    // SAFETY: `on_bus` only writes to descriptors, resets the terminal and exits, each an
    // async-signal-safe system call; it never returns to the instruction that faulted.
    let _ = unsafe { signal_hook::low_level::register(signal_hook::consts::SIGBUS, on_bus) };
}

/// Remembers the terminal's settings as they are now, for a crash to put back: call it before
/// the terminal is put in raw mode.
pub fn keep_terminal() {
    if let Ok(t) = rustix::termios::tcgetattr(std::io::stdout()) {
        let _ = TERMINAL.set(t);
    }
}

fn on_bus() {
    // SAFETY: 1 and 2 are this process's standard output and error for its whole life.
    let (out, err) = unsafe { (BorrowedFd::borrow_raw(1), BorrowedFd::borrow_raw(2)) };
    if let Some(saved) = TERMINAL.get() {
        // Out of the alternate screen, the cursor back, cooked mode back.
        let _ = rustix::io::write(out, b"\x1b[?1049l\x1b[?25h\r\n");
        let _ = rustix::termios::tcsetattr(out, rustix::termios::OptionalActions::Now, saved);
    }
    if let Some(line) = LINE.get() {
        let _ = rustix::io::write(err, line);
    }
    signal_hook::low_level::exit(1);
}
