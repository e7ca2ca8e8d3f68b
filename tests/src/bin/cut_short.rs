//! `cut_short`: a process of the swarm in a terminal, in raw mode on the alternate screen as
//! the monitor is, whose shared-memory file is cut short under it and then read. It should end
//! with the one line of `swarm_ipc::crash` and exit 1, with the terminal back as it was; it
//! prints "no fault" and exits 0 if the read did not fault.

#![allow(unsafe_code)] // a mapping read past the end of its file, on purpose

use std::io::Write as _;

fn main() {
    swarm_ipc::start("cut-short");
    swarm_ipc::crash::keep_terminal();
    let out = std::io::stdout();
    if let Ok(mut raw) = rustix::termios::tcgetattr(&out) {
        raw.make_raw();
        let _ = rustix::termios::tcsetattr(&out, rustix::termios::OptionalActions::Now, &raw);
    }
    print!("\x1b[?1049h\x1b[?25lraw mode on the alternate screen");
    let _ = std::io::stdout().flush();
    let path = format!("/dev/shm/cut-short-{}", std::process::id());
    let file = std::fs::File::options()
        .read(true)
        .write(true)
        .create_new(true)
        .open(&path)
        .expect("a file in /dev/shm");
    // Unlinked at once: the mapping outlives the name, and nothing is left behind.
    let _ = std::fs::remove_file(&path);
    file.set_len(4096).expect("a page");
    // SAFETY: a fresh shared mapping of one page of our own file, only read below.
    let page = unsafe {
        rustix::mm::mmap(
            std::ptr::null_mut(),
            4096,
            rustix::mm::ProtFlags::READ,
            rustix::mm::MapFlags::SHARED,
            &file,
            0,
        )
    }
    .expect("a mapping");
    file.set_len(0).expect("cut short");
    // SAFETY: the page is mapped; its file no longer backs it, which is the point.
    let byte = unsafe { std::ptr::read_volatile(page.cast::<u8>()) };
    println!("no fault (read {byte})");
}
