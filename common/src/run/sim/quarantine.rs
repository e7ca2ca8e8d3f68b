//! Robots an in-process run has taken out: a law that panics or commands what is not finite
//! takes its own robot out of the swarm, never the run, as the world quarantines the agent of
//! such a robot. From the next step on, nobody perceives it, it neither moves nor decides, and
//! the digest and the metrics leave it out, as they leave out a robot out of the world's roster.

use crate::model::geometry::Position;
use crate::model::id::RobotId;
use crate::model::neighbours::Seen;
use crate::run::event::{Event, EventKind};

/// The robots taken out so far, and the swarm without them.
#[derive(Clone, Debug, Default)]
pub(super) struct Quarantine {
    /// By robot index; empty while every robot is in.
    gone: Vec<bool>,
    count: usize,
    /// The robots still in: ids, positions and headings at this step, in id order, and each
    /// robot's place among them.
    ids: Vec<RobotId>,
    positions: Vec<Position>,
    headings: Vec<f64>,
    slots: Vec<usize>,
    events: Vec<Event>,
}

impl Quarantine {
    /// Whether a robot has been taken out.
    pub fn any(&self) -> bool {
        self.count > 0
    }

    /// Whether robot `i` has been taken out.
    pub fn is_gone(&self, i: usize) -> bool {
        self.gone.get(i).copied().unwrap_or(false)
    }

    /// What happened, in order: each robot taken out, as the world logs it.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Takes robot `i` of `n` out at step `k`, whose law failed deciding step `k + 1`
    /// (`why` says how).
    pub fn take_out(&mut self, n: usize, i: usize, k: u64, why: &str) {
        if self.gone.is_empty() {
            self.gone = vec![false; n];
        }
        if std::mem::replace(&mut self.gone[i], true) {
            return;
        }
        self.count += 1;
        let id = RobotId::from_index(i);
        let kind = EventKind::Quarantined;
        self.events.push(Event {
            tick: k,
            id,
            kind,
            detail: format!("{why} at step {k}"),
        });
        self.events.push(Event {
            tick: k,
            id,
            kind: EventKind::Evicted,
            detail: format!("{kind}; out of the roster from tick {}", k + 1),
        });
    }

    /// The robots still in, from every robot's position and heading at this step; which robots
    /// are out; and each robot's place among those in (that of the next robot in, for one out).
    pub fn still_in(
        &mut self,
        positions: &[Position],
        headings: &[f64],
    ) -> (Seen<'_>, &[bool], &[usize]) {
        self.ids.clear();
        self.positions.clear();
        self.headings.clear();
        self.slots.clear();
        for (i, (&p, &theta)) in positions.iter().zip(headings).enumerate() {
            self.slots.push(self.ids.len());
            if !self.is_gone(i) {
                self.ids.push(RobotId::from_index(i));
                self.positions.push(p);
                self.headings.push(theta);
            }
        }
        let seen = Seen::new(&self.ids, &self.positions, &self.headings);
        (seen, &self.gone, &self.slots)
    }

    /// Robots out in a checkpoint, which keeps no list of them: a robot out keeps no pose.
    pub fn mark(&self, robots: &mut [crate::model::state::RobotState]) {
        for (i, r) in robots.iter_mut().enumerate() {
            if self.is_gone(i) {
                r.pose.x = f64::NAN;
            }
        }
    }

    /// The robots a checkpoint [`Self::mark`]ed as out (their events are not kept).
    pub fn of_checkpoint(robots: &[crate::model::state::RobotState]) -> Self {
        let mut q = Self::default();
        for (i, r) in robots.iter().enumerate() {
            if !r.pose.x.is_finite() {
                if q.gone.is_empty() {
                    q.gone = vec![false; robots.len()];
                }
                q.gone[i] = true;
                q.count += 1;
            }
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_out_is_out_of_the_swarm_once_and_logged_as_the_world_logs_it() {
        let mut q = Quarantine::default();
        assert!(!q.any());
        q.take_out(4, 2, 119, "its law 'x' panicked (no)");
        q.take_out(4, 2, 120, "again");
        assert!(q.is_gone(2) && !q.is_gone(1) && !q.is_gone(9));
        let kinds: Vec<_> = q.events().iter().map(|e| (e.kind, e.tick)).collect();
        assert_eq!(
            kinds,
            [(EventKind::Quarantined, 119), (EventKind::Evicted, 119)]
        );
        assert_eq!(q.events()[0].id, RobotId::from_index(2));
        let at: Vec<Position> = (0..4).map(|i| Position::new(f64::from(i), 0.0)).collect();
        let (seen, gone, slots) = q.still_in(&at, &[0.0; 4]);
        assert_eq!(gone, [false, false, true, false]);
        assert_eq!(seen.len(), 3);
        assert_eq!(seen.ids()[2], RobotId::from_index(3));
        assert_eq!(slots, [0, 1, 2, 2]);
        let mut robots =
            vec![crate::model::state::RobotState::at(crate::model::state::Pose::default()); 4];
        q.mark(&mut robots);
        let back = Quarantine::of_checkpoint(&robots);
        assert!(back.is_gone(2) && back.count == 1);
    }
}
