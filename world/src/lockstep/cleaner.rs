//! Removing what dead agents left in shared memory, off the tick path: removal takes 3–30 ms
//! per sweep, which would stall the whole swarm for a tick. One worker thread takes requests
//! from a channel; requests that pile up while it works are served by one sweep, since a sweep
//! removes every dead node of the swarm.

use crossbeam::channel::{Sender, unbounded};
use swarm_ipc::wire::service_names::SwarmName;

/// The cleanup worker of one swarm; dropping it finishes the pending sweep and joins it.
pub(super) struct Cleaner {
    requests: Option<Sender<()>>,
    worker: Option<std::thread::JoinHandle<()>>,
}

impl Cleaner {
    /// A worker for `swarm`.
    pub(super) fn new(swarm: &SwarmName) -> Self {
        let (tx, rx) = unbounded::<()>();
        let swarm = swarm.to_owned();
        let worker = std::thread::Builder::new()
            .name("swarm-cleaner".into())
            .spawn(move || {
                while rx.recv().is_ok() {
                    while rx.try_recv().is_ok() {}
                    // A sweep that fails leaves the resources for `swarm-world clean`, which
                    // says what is left; the run itself is not at stake. One that gets stuck
                    // is given up, so the world's end never waits for it.
                    let _ = swarm_ipc::clean::inspect_within(
                        &swarm,
                        true,
                        swarm_ipc::clean::CLEAN_WAIT,
                    );
                }
            })
            .ok();
        Self {
            requests: worker.is_some().then_some(tx),
            worker,
        }
    }

    /// Asks for a sweep.
    pub(super) fn request(&self) {
        if let Some(tx) = &self.requests {
            let _ = tx.send(());
        }
    }
}

impl Drop for Cleaner {
    fn drop(&mut self) {
        self.requests = None;
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}
