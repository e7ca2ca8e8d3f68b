//! Standard output as every command writes it. A reader that goes away (`| head`, `| true`)
//! ends the program quietly with exit 0, as pipelines expect; any other failure to write (a
//! full disk behind `> file`) is one line and exit 1. `println!` would panic on both.

use std::io::Write as _;

/// The reader of standard output went away: nothing more can be said, and nothing is wrong.
#[derive(Debug, thiserror::Error)]
#[error("standard output was closed")]
pub struct StdoutClosed;

/// Writes `args` to standard output and flushes it.
pub fn write(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// `print!` that returns what [`write`] does.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!($($arg)*))
    };
}

/// `println!` that returns what [`write`] does.
macro_rules! sayln {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {say, sayln};
