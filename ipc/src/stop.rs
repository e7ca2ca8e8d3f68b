//! How a swarm process is asked to stop: SIGINT, SIGTERM and SIGHUP raise a flag, and a wait
//! that holds no flag of its own asks whether any of them came.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{IpcError, Result};

/// A flag that SIGINT, SIGTERM and SIGHUP set: each is a request to stop cleanly (a closed
/// terminal included), so the process removes its shared memory on the way out. iceoryx2's own
/// signal handling stays off: its `termination_requested` consumes the signal, so any library
/// call could swallow a Ctrl-C.
#[derive(Clone, Debug, Default)]
pub struct StopFlag(Arc<AtomicBool>);

/// Raised by the first SIGINT, SIGTERM or SIGHUP of a process that made a [`StopFlag`]: read
/// by waits that hold no flag of their own (a clean-up with a deadline).
static SIGNALLED: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();

/// Whether a stop signal arrived since this process first made a [`StopFlag`].
pub fn stop_signalled() -> bool {
    SIGNALLED.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

impl StopFlag {
    /// A flag raised by SIGINT, SIGTERM and SIGHUP from now on.
    pub fn on_signals() -> Result<Self> {
        let flag = Self::default();
        if SIGNALLED.get().is_none() {
            let global = Arc::new(AtomicBool::new(false));
            for signal in [
                signal_hook::consts::SIGINT,
                signal_hook::consts::SIGTERM,
                signal_hook::consts::SIGHUP,
            ] {
                signal_hook::flag::register(signal, Arc::clone(&global))
                    .map_err(|source| IpcError::Signal { signal, source })?;
            }
            let _ = SIGNALLED.set(global);
        }
        for signal in [
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGHUP,
        ] {
            signal_hook::flag::register(signal, Arc::clone(&flag.0))
                .map_err(|source| IpcError::Signal { signal, source })?;
        }
        Ok(flag)
    }

    /// Whether a stop was requested.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
