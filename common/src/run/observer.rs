//! What a run makes of its steps, made in one place for every backend: the in-process
//! simulator, the world's lockstep and the replay of a record each hand it a step's decisions
//! and poses, and it keeps the metrics (the flocking track among them), the trajectory digest
//! and the record's rows of the step.
//!
//! A step is taken in in two halves, because the backends learn them apart: the decisions of
//! step k (each robot's pose at k, its separation and the behaviour it chose) come as the robots
//! step; the poses of step k + 1 come when every robot has moved.

use serde::{Deserialize, Serialize};

use crate::model::id::{IdVec, RobotId};
use crate::model::state::{Behaviour, Pose};
use crate::run::digest::TrajectoryDigest;
use crate::run::flocking::FlockingTrack;
use crate::run::metrics::{Observation, SwarmMetrics};
use crate::run::record::RobotRecord;

/// The metrics, the digest and the record's rows of one run, step by step. A checkpoint keeps
/// the metrics and the digest; the rows are the last step's only.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Observer {
    metrics: SwarmMetrics,
    digest: TrajectoryDigest,
    /// The record's rows of the poses last taken in, kept only for a run that is recorded.
    #[serde(skip)]
    rows: Option<Vec<RobotRecord>>,
}

impl Observer {
    /// An observer that measures `metrics` (a run's, [`crate::run::config::Config::swarm_metrics`],
    /// or fewer), with an empty digest.
    pub fn new(metrics: SwarmMetrics) -> Self {
        Self {
            metrics,
            digest: TrajectoryDigest::default(),
            rows: None,
        }
    }

    /// From now on, keeps the record's rows of every step's poses, starting with `now`: the
    /// robots that are in, where they stand.
    pub fn keep_rows(&mut self, now: impl IntoIterator<Item = (RobotId, Pose, Behaviour)>) {
        self.rows = Some(now.into_iter().map(row).collect());
    }

    /// Step `k`'s decisions of the robots that took part: `obs[id]` is `None` for a robot that
    /// was out (evicted, quarantined, not yet back), whose counters stand still.
    pub fn decided_partial(&mut self, k: u64, obs: &IdVec<Option<Observation>>) {
        self.metrics.observe_partial(k, obs);
    }

    /// The poses at `step` of the robots that are in, in id order, with the behaviour each
    /// holds: the digest takes them in, and so do the rows if they are kept.
    pub fn poses(
        &mut self,
        step: u64,
        robots: impl IntoIterator<Item = (RobotId, Pose, Behaviour)>,
    ) {
        match &mut self.rows {
            Some(rows) => {
                rows.clear();
                for (id, p, b) in robots {
                    self.digest.add(step, id, p.x, p.y, p.theta);
                    rows.push(row((id, p, b)));
                }
            }
            None => {
                for (id, p, _) in robots {
                    self.digest.add(step, id, p.x, p.y, p.theta);
                }
            }
        }
    }

    /// [`Self::poses`] for a caller that takes the poses into the digest itself, later, with
    /// [`Self::digest_mut`] (the simulator, beside the next step's robots: FNV-1a takes a byte
    /// at a time, and 10,000 robots' poses are half a millisecond of it).
    pub fn poses_undigested(
        &mut self,
        robots: impl IntoIterator<Item = (RobotId, Pose, Behaviour)>,
    ) {
        if let Some(rows) = &mut self.rows {
            rows.clear();
            rows.extend(robots.into_iter().map(row));
        }
    }

    /// The digest, for a caller that takes poses into it itself ([`Self::poses_undigested`]).
    pub fn digest_mut(&mut self) -> &mut TrajectoryDigest {
        &mut self.digest
    }

    /// The record's rows of the poses last taken in (none unless [`Self::keep_rows`] asked).
    pub fn rows(&self) -> &[RobotRecord] {
        self.rows.as_deref().unwrap_or_default()
    }

    /// Takes the record's rows of the poses last taken in, for the recorder to own: the next
    /// poses fill a list of their own, so no step's rows are copied.
    pub fn take_rows(&mut self) -> Vec<RobotRecord> {
        match &mut self.rows {
            Some(rows) => {
                let n = rows.len();
                std::mem::replace(rows, Vec::with_capacity(n))
            }
            None => Vec::new(),
        }
    }

    /// The metrics so far.
    pub fn metrics(&self) -> &SwarmMetrics {
        &self.metrics
    }

    /// The metrics and the digest, for the simulator, which records its robots' metrics and
    /// takes the poses into the digest on the threads that step them.
    pub(crate) fn metrics_and_digest_mut(&mut self) -> (&mut SwarmMetrics, &mut TrajectoryDigest) {
        (&mut self.metrics, &mut self.digest)
    }

    /// The digest so far.
    pub fn digest(&self) -> TrajectoryDigest {
        self.digest
    }

    /// Takes the flocking track out, for a backend that measures it beside the robots' steps
    /// or on a thread of its own; [`Self::put_flocking`] puts it back.
    pub fn take_flocking(&mut self) -> Option<FlockingTrack> {
        self.metrics.take_flocking()
    }

    /// Puts back the flocking track [`Self::take_flocking`] took.
    pub fn put_flocking(&mut self, track: FlockingTrack) {
        self.metrics.put_flocking(track);
    }
}

fn row((id, p, b): (RobotId, Pose, Behaviour)) -> RobotRecord {
    RobotRecord {
        id,
        x: p.x,
        y: p.y,
        theta: p.theta,
        behaviour: b as u8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::preset;

    fn at(x: f64) -> Pose {
        Pose {
            x,
            y: 0.0,
            theta: 0.0,
        }
    }

    fn two(x: f64) -> [(RobotId, Pose, Behaviour); 2] {
        [
            (RobotId::FIRST, at(x), Behaviour::Free),
            (RobotId::from_index(1), at(x + 20.0), Behaviour::Attraction),
        ]
    }

    #[test]
    fn issue_23_the_digest_and_the_rows_are_of_the_poses_taken_in() {
        let cfg = preset::by_name("pair-1c").unwrap();
        let mut o = Observer::new(cfg.swarm_metrics());
        o.poses(0, two(0.0));
        assert!(o.rows().is_empty(), "rows are kept only when asked");
        o.keep_rows(two(0.0));
        assert_eq!(o.rows().len(), 2);
        o.poses(1, two(1.0));
        let mut d = TrajectoryDigest::default();
        for (step, x) in [(0, 0.0), (1, 1.0)] {
            for (id, p, _) in two(x) {
                d.add(step, id, p.x, p.y, p.theta);
            }
        }
        assert_eq!(o.digest(), d);
        assert_eq!(
            (o.rows()[1].id, o.rows()[1].x, o.rows()[1].behaviour),
            (RobotId::from_index(1), 21.0, Behaviour::Attraction as u8)
        );
        let taken = o.take_rows();
        assert_eq!(taken.len(), 2);
        assert!(o.rows().is_empty());
        o.poses(2, two(2.0));
        assert_eq!(o.rows().len(), 2, "the next poses fill rows of their own");
    }

    #[test]
    fn issue_23_a_checkpoint_holds_the_observer_as_the_two_fields_it_replaced() {
        // Checkpoints written before the observer held the metrics, then the digest: the
        // observer must encode to the same bytes, its rows left out.
        let cfg = preset::by_name("flock-2d").unwrap();
        let mut o = Observer::new(cfg.swarm_metrics());
        o.keep_rows(two(0.0));
        o.poses(0, two(0.0));
        let as_fields = crate::run::record::encode_state(&(o.metrics().clone(), o.digest()));
        let bytes = crate::run::record::encode_state(&o);
        assert_eq!(bytes, as_fields);
        let (back, _) =
            crate::run::record::decode_state::<Observer, { 1 << 20 }>(&bytes, "observer").unwrap();
        assert_eq!(back.digest(), o.digest());
        assert!(back.rows().is_empty());
    }
}
