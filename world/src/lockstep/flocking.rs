//! The flocking metrics of a multi-process run, measured on a thread of their own: they look at
//! every pair of robots every tick, which at 256 robots was half of the world's time on the
//! path every agent waits for. The world hands each tick's poses over and goes on; the thread
//! is at most a few ticks behind, and the summary waits for it.

use std::thread::JoinHandle;

use crossbeam::channel::{Receiver, Sender, bounded};
use swarm_common::model::geometry::distance;
use swarm_common::model::id::RobotId;
use swarm_common::model::state::Pose;
use swarm_common::run::flocking::FlockingTrack;

type Present = Vec<(RobotId, Pose)>;

/// What the world hands the thread.
enum Msg {
    /// One tick's robots.
    Tick(Present),
    /// A copy of the metrics so far, for a checkpoint.
    Snapshot(Sender<FlockingTrack>),
}

/// Ticks the thread may fall behind before the world waits for it.
const BEHIND: usize = 8;

pub(super) struct FlockingThread {
    ticks: Option<Sender<Msg>>,
    /// Buffers the thread is done with, so a tick allocates nothing.
    spare: Receiver<Present>,
    handle: Option<JoinHandle<FlockingTrack>>,
}

impl FlockingThread {
    pub(super) fn start(mut track: FlockingTrack) -> Self {
        let (ticks, rx) = bounded::<Msg>(BEHIND);
        let (give_back, spare) = bounded::<Present>(BEHIND + 2);
        let handle = std::thread::Builder::new()
            .name("swarm-flocking".into())
            .spawn(move || {
                for msg in rx {
                    match msg {
                        Msg::Tick(present) => {
                            track.observe(&present, |i, j| {
                                distance(present[i].1.position(), present[j].1.position())
                            });
                            let _ = give_back.try_send(present);
                        }
                        Msg::Snapshot(to) => {
                            let _ = to.send(track.clone());
                        }
                    }
                }
                track
            })
            .ok();
        Self {
            ticks: Some(ticks),
            spare,
            handle,
        }
    }

    /// Measures one tick's robots (the world's `SwarmMetrics::present`).
    pub(super) fn observe(&self, present: &[(RobotId, Pose)]) {
        let Some(ticks) = &self.ticks else { return };
        let mut buf = self.spare.try_recv().unwrap_or_default();
        buf.clear();
        buf.extend_from_slice(present);
        let _ = ticks.send(Msg::Tick(buf));
    }

    /// The metrics of every tick handed over so far (it waits for the thread to catch up).
    pub(super) fn snapshot(&self) -> Option<FlockingTrack> {
        let (to, from) = bounded(1);
        self.ticks.as_ref()?.send(Msg::Snapshot(to)).ok()?;
        from.recv().ok()
    }

    /// Waits for every tick handed over and returns the metrics.
    pub(super) fn finish(mut self) -> Option<FlockingTrack> {
        drop(self.ticks.take());
        self.handle.take()?.join().ok()
    }
}
