//! What one robot of a multi-process run needs to go on from a step to the same bits: its state,
//! its random streams (the controller's and its sensing's) and its counters. Its agent sends this
//! to the world at a checkpoint, the world keeps it in the record, and a resumed world hands it to
//! whichever agent takes the robot up, so a run can go on even when the agents died with their
//! world. (An in-process run keeps the same things in [`crate::run::sim::Checkpoint`].)

use serde::{Deserialize, Serialize};

use crate::model::id::RobotId;
use crate::model::rng::Mt19937;
use crate::model::sensing::Perception;
use crate::model::state::RobotState;
use crate::run::metrics::RobotMetrics;

/// Largest robot checkpoint decoded: a perception that remembers every peer of 4,096 robots is
/// about 100 KiB, and a forged length inside one cannot ask for more than this.
pub const MAX_ROBOT_CHECKPOINT_BYTES: usize = 1 << 20;

/// One robot at the start of a step, as its agent holds it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotCheckpoint {
    /// The run (the world's session) the state is of.
    pub session: u64,
    /// The robot.
    pub id: RobotId,
    /// The step it is at: the next it takes is from here.
    pub step: u64,
    /// Pose, command and driven velocity.
    pub state: RobotState,
    /// The controller's random stream.
    pub rng: Mt19937,
    /// BSRT counters and the rest of its metrics.
    pub metrics: RobotMetrics,
    /// Its perception's memory and random stream (delay buffers, last readings).
    pub perception: Perception,
}

impl RobotCheckpoint {
    /// The checkpoint as bytes (bincode, through serde).
    pub fn encode(&self) -> Vec<u8> {
        crate::run::record::encode_state(self)
    }

    /// A checkpoint from bytes [`Self::encode`] made, every length checked against a bound
    /// before anything is allocated; bytes left over are refused too.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let (cp, used) = crate::run::record::decode_state::<Self, MAX_ROBOT_CHECKPOINT_BYTES>(
            bytes,
            "the robot's checkpoint",
        )?;
        if used != bytes.len() {
            return Err(format!(
                "the robot's checkpoint has {} bytes after its end",
                bytes.len() - used
            ));
        }
        Ok(cp)
    }
}

/// The checkpoints of every robot of a run in one buffer that each agent reads only its own part
/// of, with the poses every robot had at the checkpoint (an agent's view of its peers at its
/// first step). A count N of robots, then `N + 2` offsets (little-endian u64) into the bytes after
/// them, then the bytes: robot `id`'s part runs from offset `id - 1` to offset `id` (empty: a
/// robot out of the roster when the checkpoint was taken), and the poses, 24 bytes a robot (x,
/// y, θ), from offset N to offset N + 1.
pub mod table {
    use super::RobotId;
    use crate::model::state::Pose;

    /// The table of `parts` (robot 1's first) and of `poses` (one per robot).
    pub fn encode(parts: &[Option<Vec<u8>>], poses: &[Pose]) -> Vec<u8> {
        let flat: Vec<u8> = poses
            .iter()
            .flat_map(|p| [p.x.to_le_bytes(), p.y.to_le_bytes(), p.theta.to_le_bytes()])
            .flatten()
            .collect();
        let body: usize = parts.iter().flatten().map(Vec::len).sum::<usize>() + flat.len();
        let mut out = Vec::with_capacity(8 * (parts.len() + 3) + body);
        out.extend_from_slice(&(parts.len() as u64).to_le_bytes());
        let mut at = 0u64;
        out.extend_from_slice(&at.to_le_bytes());
        for p in parts {
            at += p.as_ref().map_or(0, Vec::len) as u64;
            out.extend_from_slice(&at.to_le_bytes());
        }
        at += flat.len() as u64;
        out.extend_from_slice(&at.to_le_bytes());
        for p in parts.iter().flatten() {
            out.extend_from_slice(p);
        }
        out.extend_from_slice(&flat);
        out
    }

    /// Part `i` of `table` (the robots', then the poses).
    fn nth(table: &[u8], i: usize) -> Result<Option<&[u8]>, String> {
        let word = |i: usize| -> Option<u64> {
            let b = table.get(8 * i..8 * i + 8)?;
            Some(u64::from_le_bytes(b.try_into().ok()?))
        };
        let bad = || "the table of robot checkpoints is damaged".to_owned();
        let count = usize::try_from(word(0).ok_or_else(bad)?).map_err(|_| bad())?;
        if i > count {
            return Ok(None);
        }
        let body = 8usize
            .checked_mul(count.checked_add(3).ok_or_else(bad)?)
            .ok_or_else(bad)?;
        let (Some(from), Some(to)) = (word(1 + i), word(2 + i)) else {
            return Err(bad());
        };
        let (from, to) = (
            usize::try_from(from).map_err(|_| bad())?,
            usize::try_from(to).map_err(|_| bad())?,
        );
        if from > to {
            return Err(bad());
        }
        let part = table
            .get(body.checked_add(from).ok_or_else(bad)?..body.checked_add(to).ok_or_else(bad)?)
            .ok_or_else(bad)?;
        Ok(Some(part))
    }

    /// How many robots the table is of.
    fn count(table: &[u8]) -> Option<usize> {
        let b = table.get(..8)?;
        usize::try_from(u64::from_le_bytes(b.try_into().ok()?)).ok()
    }

    /// Robot `id`'s part of `table`: `Ok(None)` if it has none, `Err` if the table is not one.
    pub fn part(table: &[u8], id: RobotId) -> Result<Option<&[u8]>, String> {
        let n = count(table).ok_or("the table of robot checkpoints is damaged")?;
        if id.index() >= n {
            return Ok(None);
        }
        Ok(nth(table, id.index())?.filter(|p| !p.is_empty()))
    }

    /// Every robot's pose at the checkpoint, by id.
    pub fn poses(table: &[u8]) -> Result<Vec<Pose>, String> {
        let bad = || "the table's poses are damaged".to_owned();
        let n = count(table).ok_or_else(bad)?;
        let flat = nth(table, n)?.ok_or_else(bad)?;
        if Some(flat.len()) != n.checked_mul(24) {
            return Err(bad());
        }
        Ok(flat
            .chunks_exact(24)
            .map(|c| {
                let f = |b: &[u8]| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
                Pose {
                    x: f(&c[..8]),
                    y: f(&c[8..16]),
                    theta: f(&c[16..]),
                }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sensing::Sensing;
    use crate::model::state::Pose;

    #[test]
    fn a_table_gives_each_robot_its_own_part_and_refuses_damage() {
        let id = |i| RobotId::new(i).unwrap();
        let at = |x: f64| Pose {
            x,
            y: -x,
            theta: x / 10.0,
        };
        let t = table::encode(
            &[Some(vec![1, 2]), None, Some(vec![3])],
            &[at(1.0), at(2.0), at(3.5)],
        );
        assert_eq!(table::poses(&t).unwrap(), vec![at(1.0), at(2.0), at(3.5)]);
        assert_eq!(table::part(&t, id(1)).unwrap(), Some(&[1u8, 2][..]));
        assert_eq!(table::part(&t, id(2)).unwrap(), None);
        assert_eq!(table::part(&t, id(3)).unwrap(), Some(&[3u8][..]));
        assert_eq!(table::part(&t, id(4)).unwrap(), None);
        for cut in 0..t.len() {
            // A table cut short never gives a part that runs past its end, nor panics.
            let _ = table::part(&t[..cut], id(3));
            assert!(table::poses(&t[..cut]).is_err());
        }
        let mut forged = t.clone();
        forged[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(table::part(&forged, id(3)).is_err());
    }

    #[test]
    fn a_robot_checkpoint_round_trips_and_refuses_trailing_bytes() {
        let id = RobotId::new(2).unwrap();
        let cp = RobotCheckpoint {
            session: 7,
            id,
            step: 40,
            state: RobotState::at(Pose {
                x: 1.0,
                y: 2.0,
                theta: 0.5,
            }),
            rng: Mt19937::per_robot(3, id),
            metrics: RobotMetrics::default(),
            perception: Perception::new(Sensing::default(), 4, 3, id, 0),
        };
        let bytes = cp.encode();
        let back = RobotCheckpoint::decode(&bytes).unwrap();
        assert_eq!(back.encode(), bytes);
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(RobotCheckpoint::decode(&longer).is_err());
        assert!(RobotCheckpoint::decode(&bytes[..bytes.len() / 2]).is_err());
    }
}
