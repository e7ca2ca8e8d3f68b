//! What the world makes of each tick once every robot has stepped: the robots move in the
//! roster, the observer takes the step in (metrics, flocking track, digest, the record's
//! rows), and the record and the monitors get the step and its new events.

use swarm_common::model::id::RobotId;
use swarm_common::model::state::{Behaviour, Pose};
use swarm_common::run::metrics::Observation;
use swarm_ipc::wire::EventMsg;

use super::Lockstep;
use super::members::Members;

impl Lockstep<'_> {
    pub(super) fn record(&mut self, k: u64) {
        let obs = &mut self.obs;
        // Robots out of the roster (evicted, not yet back) neither moved nor decided.
        self.members.advance(|id, moved| {
            obs[id] = moved.map(|(prev, next)| Observation {
                pose: prev.state().pose,
                separation: next.separation(),
                behaviour: next.behaviour(),
                // What the agent says it commanded; the actual speed is measured from the
                // poses.
                commanded_v: Some(next.v),
            });
        });
        self.observer.decided_partial(k, &self.obs);
        if let Some(f) = &self.flocking {
            f.observe(self.observer.metrics().present());
        }
        self.step = k + 1;
        self.observer.poses(self.step, roster_poses(&self.members));
        if self.ports.relays() {
            let _ = self.ports.snapshot(self.members.current().values());
        }
    }

    /// Publishes the events not yet published to the monitors.
    pub(super) fn publish_events(&mut self) {
        for e in self
            .faults
            .events
            .get(self.events_sent..)
            .unwrap_or_default()
        {
            self.ports.event(&EventMsg::new(self.session, e));
        }
        self.events_sent = self.faults.events.len();
    }

    /// Adds step `step` (every robot present) and the new events to the record, and publishes
    /// the new events to the monitors.
    pub(super) fn write_record(&mut self, step: u64) -> anyhow::Result<()> {
        self.publish_events();
        let Some(r) = &mut self.recorder else {
            return Ok(());
        };
        r.step(step, self.observer.take_rows())?;
        r.events(&self.faults.events)
    }
}

/// The roster's robots where they stand, in id order, with the behaviour each holds.
pub(super) fn roster_poses(
    members: &Members,
) -> impl Iterator<Item = (RobotId, Pose, Behaviour)> + '_ {
    members.roster().ids().map(|id| {
        let s = members.current()[id].state();
        (id, s.pose, s.command.behaviour)
    })
}
