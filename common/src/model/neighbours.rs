//! The peers one robot decides among at one step: who each is, where, which way it heads and
//! how far it is, in ascending id order (the order the original sums them in, which matters for
//! the last bit).

use crate::model::geometry::{Position, distances_from};
use crate::model::id::RobotId;

/// What a robot has of its peers before it measures them: ids, positions and headings, one of
/// each per peer, in ascending id order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Seen<'a> {
    ids: &'a [RobotId],
    positions: &'a [Position],
    headings: &'a [f64],
}

impl<'a> Seen<'a> {
    /// Peers `ids[j]` at `positions[j]`, heading `headings[j]` (radians).
    ///
    /// # Panics
    /// If the three are not of one length.
    pub fn new(ids: &'a [RobotId], positions: &'a [Position], headings: &'a [f64]) -> Self {
        assert!(
            ids.len() == positions.len() && ids.len() == headings.len(),
            "one id, position and heading per peer"
        );
        Self {
            ids,
            positions,
            headings,
        }
    }

    /// The peers' ids.
    pub fn ids(&self) -> &'a [RobotId] {
        self.ids
    }

    /// The peers' positions.
    pub fn positions(&self) -> &'a [Position] {
        self.positions
    }

    /// The peers' headings.
    pub fn headings(&self) -> &'a [f64] {
        self.headings
    }

    /// How many peers.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    fn split(self, at: usize) -> (Self, Self) {
        let (i0, i1) = self.ids.split_at(at);
        let (p0, p1) = self.positions.split_at(at);
        let (h0, h1) = self.headings.split_at(at);
        (Self::new(i0, p0, h0), Self::new(i1, p1, h1))
    }

    fn tail(self, from: usize) -> Self {
        self.split(from).1
    }
}

/// Peers gathered for one step (ids, positions and headings side by side), kept from step to
/// step to reuse the allocations: what a perception or an agent's table hands to [`Peers`].
#[derive(Clone, Debug, Default)]
pub struct Gathered {
    ids: Vec<RobotId>,
    positions: Vec<Position>,
    headings: Vec<f64>,
}

impl Gathered {
    /// Forgets the last step's peers.
    pub fn clear(&mut self) {
        self.ids.clear();
        self.positions.clear();
        self.headings.clear();
    }

    /// Adds peer `id` at `position`, heading `heading` (peers are added in id order).
    pub fn push(&mut self, id: RobotId, position: Position, heading: f64) {
        self.ids.push(id);
        self.positions.push(position);
        self.headings.push(heading);
    }

    /// Forgets the last step's peers and gathers `peers` (id, position, heading), in id order.
    pub fn fill(&mut self, peers: impl IntoIterator<Item = (RobotId, Position, f64)>) -> Seen<'_> {
        self.clear();
        for (id, position, heading) in peers {
            self.push(id, position, heading);
        }
        self.seen()
    }

    /// The peers gathered.
    pub fn seen(&self) -> Seen<'_> {
        Seen::new(&self.ids, &self.positions, &self.headings)
    }
}

/// One peer as a control law sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Its id.
    pub id: RobotId,
    /// Where the robot perceives it, metres.
    pub position: Position,
    /// Its heading, radians.
    pub heading: f64,
    /// Its distance from the robot, metres, as the model measures distances.
    pub distance: f64,
}

/// The peers of one robot at one step, measured, as up to two runs of slices. The in-process
/// simulator passes one row of its distance matrix split around the robot itself; an agent
/// passes what it heard and measured.
#[derive(Clone, Copy, Debug)]
pub struct Peers<'a> {
    runs: [(Seen<'a>, &'a [f64]); 2],
}

impl<'a> Peers<'a> {
    /// Peers `seen`, `distances[j]` away from the robot.
    ///
    /// # Panics
    /// If there is not one distance per peer.
    pub fn new(seen: Seen<'a>, distances: &'a [f64]) -> Self {
        assert_eq!(seen.len(), distances.len(), "one distance per peer");
        Self {
            runs: [(seen, distances), (Seen::default(), &[])],
        }
    }

    /// None at all.
    pub fn none() -> Self {
        Self::new(Seen::default(), &[])
    }

    /// The robot at index `me` of `all` among the others, with `row[j]` its distance to robot
    /// `j` (`row[me]` is not read).
    ///
    /// # Panics
    /// If there is not one distance per robot.
    pub fn without(all: Seen<'a>, row: &'a [f64], me: usize) -> Self {
        assert_eq!(all.len(), row.len(), "one distance per robot");
        let (before, rest) = all.split(me);
        Self {
            runs: [(before, &row[..me]), (rest.tail(1), &row[me + 1..])],
        }
    }

    /// [`Self::without`] with the robot's distances in two runs: `before[j]` to robot `j`
    /// for the robots before it, `after[j]` to robot `me + 1 + j` for those after it.
    ///
    /// # Panics
    /// If there is not one distance per robot.
    pub fn around(all: Seen<'a>, before: &'a [f64], after: &'a [f64], me: usize) -> Self {
        assert_eq!(
            all.len(),
            before.len() + 1 + after.len(),
            "one distance per robot"
        );
        let (first, rest) = all.split(me);
        Self {
            runs: [(first, before), (rest.tail(1), after)],
        }
    }

    /// Peers `seen` from `me`, measured into `scratch`.
    pub fn measure(me: Position, seen: Seen<'a>, scratch: &'a mut Vec<f64>) -> Self {
        scratch.clear();
        scratch.resize(seen.len(), 0.0);
        distances_from(me, seen.positions, scratch);
        Self::new(seen, scratch)
    }

    /// Positions and distances, run by run, in id order: what the subswarm sums read.
    pub(crate) fn positions(&self) -> impl Iterator<Item = (&'a [Position], &'a [f64])> + use<'a> {
        self.runs.into_iter().map(|(s, d)| (s.positions, d))
    }

    /// Every peer, in id order.
    pub fn iter(&self) -> impl Iterator<Item = Neighbour> + use<'a> {
        self.runs.into_iter().flat_map(|(s, d)| {
            (0..s.len()).map(move |j| Neighbour {
                id: s.ids[j],
                position: s.positions[j],
                heading: s.headings[j],
                distance: d[j],
            })
        })
    }

    /// How many peers.
    pub fn len(&self) -> usize {
        self.runs.iter().map(|(s, _)| s.len()).sum()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The first peer's position (the pair model's only peer).
    pub fn first(&self) -> Option<Position> {
        self.positions().find_map(|(p, _)| p.first().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_split_around_the_robot_gives_every_other_peer_in_id_order() {
        let ids: Vec<RobotId> = RobotId::all(4).collect();
        let positions: Vec<Position> = (0..4).map(|i| Position::new(f64::from(i), 0.0)).collect();
        let headings = [0.0, 0.1, 0.2, 0.3];
        let row = [1.0, 0.0, 1.0, 2.0];
        let peers = Peers::without(Seen::new(&ids, &positions, &headings), &row, 1);
        let seen: Vec<_> = peers
            .iter()
            .map(|n| (n.id.get(), n.heading, n.distance))
            .collect();
        assert_eq!(seen, [(1, 0.0, 1.0), (3, 0.2, 1.0), (4, 0.3, 2.0)]);
        assert_eq!(peers.len(), 3);
        assert_eq!(peers.first(), Some(Position::new(0.0, 0.0)));
    }
}
