//! What a robot perceives of its peers: a limited range, Gaussian noise on each position, a
//! delay of whole steps and lost readings. The dissertation assumes "no time delays … each robot
//! knows the position of every other robot" (§4.5); this is the question of what happens when it
//! does not.
//!
//! A [`Perception`] sits between the poses a robot receives and its step. Both backends feed it
//! the true positions of the same peers in the same order, and it draws from a stream of its
//! own, so a noisy, late, lossy swarm is as deterministic as the ideal one: the in-process and
//! multi-process runs of one seed give one digest. The model's own stream (free action) is not
//! touched, which keeps every run without a `[sensing]` table what it was, to the bit.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::model::geometry::{Position, within};
use crate::model::id::{IdVec, RobotId};
use crate::model::neighbours::{Gathered, Seen};
use crate::model::rng::Mt19937;
use crate::model::state::Pose;

/// The `[sensing]` table of a configuration. Every field absent or 0 is the dissertation's
/// perfect, instant knowledge of every peer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensing {
    /// Peers farther than this are not seen, metres (0: every peer is seen).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub range_m: f64,
    /// Standard deviation of the Gaussian noise added to each axis of a seen peer's position,
    /// metres.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub noise_sd_m: f64,
    /// A robot steps at `k` on its peers' positions of step `k − delay_steps` (the start
    /// positions while `k < delay_steps`).
    #[serde(default, skip_serializing_if = "is_zero_steps")]
    pub delay_steps: u64,
    /// The chance that a peer's reading is missing at a step, in [0, 1); the robot then uses
    /// the last reading it had of that peer.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub loss: f64,
    /// The mean length of a run of lost readings of one peer, steps (0: each reading is lost on
    /// its own, with chance `loss`). Above 0 the losses come in bursts, as a radio's do: each
    /// link is a Gilbert–Elliott chain, good (heard) or bad (lost), that leaves the bad state
    /// with chance `1/loss_burst_steps` a step and enters it so that `loss` of the readings are
    /// lost in the long run. Every link starts good.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub loss_burst_steps: f64,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero_steps(v: &u64) -> bool {
    *v == 0
}

impl Sensing {
    /// Whether this is perfect sensing (nothing to simulate).
    pub fn is_ideal(&self) -> bool {
        *self == Self::default()
    }

    /// A bursty link's chances a step: of leaving the bad state, and of entering it.
    fn burst_chances(&self) -> (f64, f64) {
        let leave = 1.0 / self.loss_burst_steps;
        (leave, self.loss * leave / (1.0 - self.loss))
    }
}

/// The poses one robot has received of one peer, the newest last, as many as the delay needs.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Received(VecDeque<(u64, Pose)>);

impl Received {
    fn push(&mut self, step: u64, at: Pose, keep: usize) {
        self.0.push_back((step, at));
        while self.0.len() > keep {
            self.0.pop_front();
        }
    }

    /// The pose of `step`, or the oldest kept (a peer met later than `step`).
    fn at(&self, step: u64) -> Option<Pose> {
        self.0
            .iter()
            .find(|(s, _)| *s == step)
            .or_else(|| self.0.front())
            .map(|&(_, p)| p)
    }
}

/// The true poses of a whole swarm over the last `delay_steps + 1` steps, the oldest first:
/// one history that every robot of an in-process run reads its delayed peers from. It is what
/// each robot's own [`Perception`] would keep when every robot sees every peer from step 0, in
/// N × (d + 1) poses instead of N² × (d + 1).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DelayLine {
    keep: usize,
    rows: VecDeque<Vec<Pose>>,
}

impl DelayLine {
    /// A line for `sensing`'s delay.
    pub fn new(sensing: &Sensing) -> Self {
        Self {
            keep: keep(sensing),
            rows: VecDeque::new(),
        }
    }

    /// Whether this could be the line of a swarm of `robots` under `sensing` (a checkpoint read
    /// back is input): no more steps than the delay keeps, each of every robot.
    pub fn fits(&self, sensing: &Sensing, robots: usize) -> bool {
        self.keep == keep(sensing)
            && self.rows.len() <= self.keep
            && self.rows.iter().all(|r| r.len() == robots)
    }

    /// Bytes a line takes for `robots` robots under `sensing` once it is full.
    pub fn bytes(sensing: &Sensing, robots: usize) -> u64 {
        (robots as u64)
            .saturating_mul(sensing.delay_steps.saturating_add(1))
            .saturating_mul(std::mem::size_of::<Pose>() as u64)
    }

    /// Adds the true poses of the next step and gives the ones a robot perceives at it: those of
    /// `delay_steps` steps before, or of the first step while there are not that many.
    pub fn push<'a>(&'a mut self, now: &'a [Pose]) -> &'a [Pose] {
        // The oldest row's allocation is reused once the line is full.
        let mut row = if self.rows.len() >= self.keep {
            self.rows.pop_front().unwrap_or_default()
        } else {
            Vec::with_capacity(now.len())
        };
        row.clear();
        row.extend_from_slice(now);
        self.rows.push_back(row);
        self.rows.front().map_or(now, Vec::as_slice)
    }
}

/// How many steps of positions a delay needs kept: the delayed one and every one after it.
fn keep(sensing: &Sensing) -> usize {
    usize::try_from(sensing.delay_steps)
        .unwrap_or(usize::MAX)
        .saturating_add(1)
}

/// A [`Sensing`] table with every field written, for encodings that have no field names.
mod every_field {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::Sensing;

    #[allow(clippy::trivially_copy_pass_by_ref)] // serde's `with` passes a reference
    pub(super) fn serialize<S: Serializer>(s: &Sensing, to: S) -> Result<S::Ok, S::Error> {
        (
            s.range_m,
            s.noise_sd_m,
            s.delay_steps,
            s.loss,
            s.loss_burst_steps,
        )
            .serialize(to)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(from: D) -> Result<Sensing, D::Error> {
        let (range_m, noise_sd_m, delay_steps, loss, loss_burst_steps) =
            Deserialize::deserialize(from)?;
        Ok(Sensing {
            range_m,
            noise_sd_m,
            delay_steps,
            loss,
            loss_burst_steps,
        })
    }
}

/// One robot's perception of its peers under a [`Sensing`] table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Perception {
    // Not as the configuration writes it: a checkpoint is bincode, and the table's
    // `skip_serializing_if` would leave out a field bincode then reads anyway (a perception
    // with a range but no noise did not decode).
    #[serde(with = "every_field")]
    sensing: Sensing,
    /// The robot itself: its own delayed position is what a range is measured from.
    me: RobotId,
    rng: Mt19937,
    /// Per peer, what the robot received of it over the delay (empty for a perception fed
    /// delayed positions from a [`DelayLine`]).
    received: IdVec<Received>,
    /// What the robot last perceived of each peer, the reading a lost one is replaced with
    /// (empty without losses, where no reading is ever replaced).
    last: IdVec<Option<Pose>>,
    /// Per peer, whether its link is in the bad state of its Gilbert–Elliott chain (empty
    /// unless losses come in bursts).
    bad: IdVec<bool>,
}

impl Perception {
    /// The perception of robot `me` in a swarm of `count`, from step `from` (0, or the tick a
    /// restarted robot rejoined at: its predecessor's memory died with it).
    pub fn new(sensing: Sensing, count: usize, seed: u64, me: RobotId, from: u64) -> Self {
        Self::with_memory(sensing, count, seed, me, from, count)
    }

    /// The perception of robot `me` for a caller that delays the positions itself, with one
    /// [`DelayLine`] for the whole swarm, and passes them to [`Self::perceive_delayed`].
    pub fn delayed_elsewhere(sensing: Sensing, count: usize, seed: u64, me: RobotId) -> Self {
        Self::with_memory(sensing, count, seed, me, 0, 0)
    }

    fn with_memory(
        sensing: Sensing,
        count: usize,
        seed: u64,
        me: RobotId,
        from: u64,
        delayed_here: usize,
    ) -> Self {
        Self {
            sensing,
            me,
            rng: Mt19937::sensing(seed, me, from),
            received: IdVec::from_fn(delayed_here, |_| Received::default()),
            last: IdVec::filled(if sensing.loss > 0.0 { count } else { 0 }, None),
            bad: IdVec::filled(
                if sensing.loss_burst_steps > 0.0 {
                    count
                } else {
                    0
                },
                false,
            ),
        }
    }

    /// Bytes the perceptions of a whole swarm of `robots` take beyond their [`DelayLine`]: the
    /// last reading of every peer, when readings can be lost.
    pub fn swarm_bytes(sensing: &Sensing, robots: usize) -> u64 {
        let per_link = if sensing.loss > 0.0 {
            std::mem::size_of::<Option<Pose>>() as u64 + u64::from(sensing.loss_burst_steps > 0.0)
        } else {
            0
        };
        (robots as u64)
            .saturating_mul(robots as u64)
            .saturating_mul(per_link)
    }

    /// Whether this perception changes anything (else a caller may skip it).
    pub fn is_ideal(&self) -> bool {
        self.sensing.is_ideal()
    }

    /// What the robot at `me` perceives at step `k` of the peers it was given, in their order.
    ///
    /// `peers` are the true poses at step `k`, in ascending id order. Draws, per peer: one for
    /// the loss (when `loss > 0`), then two for the noise (when `noise_sd_m > 0` and the peer is
    /// seen and not lost). A peer out of range is not perceived; a lost one is perceived where
    /// it was last perceived, or not at all if it never was. Noise is on the position; a
    /// heading is read as it was at the delayed step. The range is measured between the peer
    /// and the robot as both were at the delayed step: a delay is the age of a reading, and a
    /// range compares the two of one moment (measured from the robot's position now, a peer
    /// that moved with it would drift out of range over the delay).
    ///
    /// What it perceives goes into the caller's `out`: one buffer for every robot a caller
    /// steps, where a buffer each would be a few cache misses a robot and step in a large swarm.
    pub fn perceive<'g>(
        &mut self,
        k: u64,
        me: Position,
        peers: impl IntoIterator<Item = (RobotId, Pose)>,
        out: &'g mut Gathered,
    ) -> Seen<'g> {
        let (keep, delay) = (keep(&self.sensing), self.sensing.delay_steps);
        let me = match self.received.get_mut(self.me) {
            Some(own) if delay > 0 => {
                own.push(k, Pose::at(me, 0.0), keep);
                own.at(k.saturating_sub(delay)).map_or(me, |p| p.position())
            }
            _ => me,
        };
        out.clear();
        for (id, now) in peers {
            let Some(received) = self.received.get_mut(id) else {
                continue;
            };
            received.push(k, now, keep);
            let delayed = received.at(k.saturating_sub(delay)).unwrap_or(now);
            self.sense(me, id, delayed, out);
        }
        out.seen()
    }

    /// [`Self::perceive`] of peers whose poses are already those of the delayed step, as a
    /// [`DelayLine`] gives them, seen from `me`, the robot's own position at that step: the
    /// same draws, in the same order, to the same result.
    pub fn perceive_delayed<'g>(
        &mut self,
        me: Position,
        peers: impl IntoIterator<Item = (RobotId, Pose)>,
        out: &'g mut Gathered,
    ) -> Seen<'g> {
        out.clear();
        for (id, delayed) in peers {
            self.sense(me, id, delayed, out);
        }
        out.seen()
    }

    /// [`Self::perceive_delayed`] of peers its caller knows to be within the range (on a grid),
    /// of a perception that loses no reading: the same draws, in the same order, to the same
    /// result, without measuring the range again.
    pub fn perceive_in_range<'g>(
        &mut self,
        peers: impl IntoIterator<Item = (RobotId, Pose)>,
        out: &'g mut Gathered,
    ) -> Seen<'g> {
        debug_assert!(
            self.sensing.loss == 0.0,
            "a lost reading draws for every peer"
        );
        out.fill(peers.into_iter().map(|(id, delayed)| {
            let p = self.noisy(delayed);
            (id, p.position(), p.theta)
        }))
    }

    /// `delayed` with the noise on its position.
    #[inline]
    fn noisy(&mut self, delayed: Pose) -> Pose {
        let sd = self.sensing.noise_sd_m;
        if sd > 0.0 {
            let (nx, ny) = gaussian_pair(&mut self.rng);
            Pose {
                x: delayed.x + sd * nx,
                y: delayed.y + sd * ny,
                theta: delayed.theta,
            }
        } else {
            delayed
        }
    }

    /// Range, loss and noise on one peer seen at `delayed`.
    fn sense(&mut self, me: Position, id: RobotId, delayed: Pose, out: &mut Gathered) {
        let s = self.sensing;
        // One draw per peer either way: a bursty link moves its chain with it.
        let lost = s.loss > 0.0 && {
            let u = self.rng.next_f64();
            match self.bad.get_mut(id) {
                Some(bad) => {
                    let (leave, enter) = s.burst_chances();
                    *bad = if *bad { u >= leave } else { u < enter };
                    *bad
                }
                None => u < s.loss,
            }
        };
        let reading = if lost {
            self.last.get(id).copied().flatten()
        } else {
            (s.range_m == 0.0 || within(me, delayed.position(), s.range_m))
                .then(|| self.noisy(delayed))
        };
        if let Some(last) = self.last.get_mut(id) {
            *last = reading;
        }
        if let Some(p) = reading {
            out.push(id, p.position(), p.theta);
        }
    }
}

/// Two independent standard normal deviates (Box–Muller) from two uniform draws.
fn gaussian_pair(rng: &mut Mt19937) -> (f64, f64) {
    // 1 − u is in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - rng.next_f64();
    let u2 = rng.next_f64();
    let r = (-2.0 * u1.ln()).sqrt();
    let a = std::f64::consts::TAU * u2;
    (r * a.cos(), r * a.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(n: usize) -> impl Iterator<Item = RobotId> {
        RobotId::all(n)
    }

    fn perception(s: Sensing) -> Perception {
        Perception::new(s, 3, 1, RobotId::FIRST, 0)
    }

    /// Peers 2 and 3 at step k: x = k and x = 100 + k.
    fn peers(k: u64) -> Vec<(RobotId, Pose)> {
        ids(3)
            .skip(1)
            .zip([k as f64, 100.0 + k as f64])
            .map(|(id, x)| (id, at(x, 0.0)))
            .collect()
    }

    /// A pose at (x, y) heading along x.
    fn at(x: f64, y: f64) -> Pose {
        Pose::at(Position::new(x, y), 0.0)
    }

    #[test]
    fn ideal_sensing_passes_the_true_positions_through() {
        let mut p = perception(Sensing::default());
        let mut out = Gathered::default();
        let seen = p
            .perceive(5, Position::origin(), peers(5), &mut out)
            .positions()
            .to_vec();
        assert_eq!(
            seen,
            vec![Position::new(5.0, 0.0), Position::new(105.0, 0.0)]
        );
    }

    #[test]
    fn a_delay_steps_on_the_positions_of_d_steps_before_and_the_start_until_then() {
        let mut p = perception(Sensing {
            delay_steps: 3,
            ..Sensing::default()
        });
        let mut out = Gathered::default();
        let mut xs = Vec::new();
        for k in 0..6 {
            xs.push(
                p.perceive(k, Position::origin(), peers(k), &mut out)
                    .positions()[0]
                    .x,
            );
        }
        assert_eq!(xs, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0]);
    }

    #[test]
    fn issue_21_one_shared_delay_line_perceives_what_every_robot_s_own_memory_does() {
        let s = Sensing {
            range_m: 120.0,
            noise_sd_m: 0.5,
            delay_steps: 4,
            loss: 0.25,
            loss_burst_steps: 6.0,
        };
        let n = 5;
        let truth = |k: u64| -> Vec<Pose> {
            (0..n)
                .map(|j| Pose {
                    theta: k as f64 * 0.01 * j as f64,
                    ..at(k as f64 * (j as f64 + 1.0), 30.0 * j as f64)
                })
                .collect()
        };
        let mut own: Vec<Perception> = ids(n).map(|me| Perception::new(s, n, 9, me, 0)).collect();
        let mut shared: Vec<Perception> = ids(n)
            .map(|me| Perception::delayed_elsewhere(s, n, 9, me))
            .collect();
        let mut line = DelayLine::new(&s);
        let mut out = Gathered::default();
        for k in 0..40 {
            let now = truth(k);
            let delayed = line.push(&now).to_vec();
            for i in 0..n {
                let others = |at: &[Pose]| -> Vec<(RobotId, Pose)> {
                    ids(n)
                        .zip(at.to_vec())
                        .filter(|(id, _)| id.index() != i)
                        .collect()
                };
                let me = now[i].position();
                let a = own[i].perceive(k, me, others(&now), &mut out);
                let a = (
                    a.positions().to_vec(),
                    a.headings().to_vec(),
                    a.ids().to_vec(),
                );
                let b =
                    shared[i].perceive_delayed(delayed[i].position(), others(&delayed), &mut out);
                let b = (
                    b.positions().to_vec(),
                    b.headings().to_vec(),
                    b.ids().to_vec(),
                );
                assert_eq!(a, b, "robot {i} at step {k}");
            }
        }
        // The line keeps delay + 1 steps of the swarm, not one per robot and peer.
        assert_eq!(DelayLine::bytes(&s, n), 5 * 5 * 24);
    }

    #[test]
    fn issue_24_a_range_is_measured_between_two_positions_of_one_moment() {
        // Robot 1 and its peer move together along x, 10 m apart, 1 m a step; the reading is 5
        // steps old. Measured from where robot 1 is now, the peer's old place is 15 m away and
        // out of a 12 m range; measured from where robot 1 was then, 10 m and in.
        let mut p = Perception::new(
            Sensing {
                range_m: 12.0,
                delay_steps: 5,
                ..Sensing::default()
            },
            2,
            1,
            RobotId::FIRST,
            0,
        );
        let mut out = Gathered::default();
        let two = RobotId::from_index(1);
        for k in 0..20u64 {
            let x = k as f64;
            let seen = p.perceive(
                k,
                Position::new(x, 0.0),
                [(two, at(x + 10.0, 0.0))],
                &mut out,
            );
            assert_eq!(
                seen.len(),
                1,
                "step {k}: the peer kept pace and stayed in range"
            );
        }
    }

    #[test]
    fn peers_out_of_range_are_not_seen() {
        let mut p = perception(Sensing {
            range_m: 50.0,
            ..Sensing::default()
        });
        let mut out = Gathered::default();
        assert_eq!(
            p.perceive(0, Position::origin(), peers(0), &mut out).len(),
            1
        );
    }

    #[test]
    fn a_lost_reading_is_the_last_one_and_losses_come_at_the_asked_rate() {
        let mut p = Perception::new(
            Sensing {
                loss: 0.3,
                ..Sensing::default()
            },
            2,
            7,
            RobotId::FIRST,
            0,
        );
        let mut out = Gathered::default();
        let two = RobotId::from_index(1);
        let (mut stale, steps) = (0u32, 20_000u64);
        for k in 0..steps {
            let x = p
                .perceive(k, Position::origin(), [(two, at(k as f64, 0.0))], &mut out)
                .positions()[0]
                .x;
            assert!(x <= k as f64);
            stale += u32::from(x < k as f64);
        }
        let rate = f64::from(stale) / steps as f64;
        assert!((rate - 0.3).abs() < 0.02, "loss rate {rate}");
    }

    /// Over `steps` steps of one link under `s`: the share of readings lost, and the mean
    /// length of a run of losses.
    fn losses(s: Sensing, steps: u64) -> (f64, f64) {
        let mut p = Perception::new(s, 2, 11, RobotId::FIRST, 0);
        let mut out = Gathered::default();
        let two = RobotId::from_index(1);
        let (mut lost, mut runs, mut was) = (0u64, 0u64, false);
        for k in 0..steps {
            // None at all: lost before any reading came.
            let x = p
                .perceive(k, Position::origin(), [(two, at(k as f64, 0.0))], &mut out)
                .positions()
                .first()
                .map_or(f64::NEG_INFINITY, |q| q.x);
            // Readings move on a metre a step: an older one is a lost one.
            let is = x < k as f64;
            lost += u64::from(is);
            runs += u64::from(is && !was);
            was = is;
        }
        (lost as f64 / steps as f64, lost as f64 / runs.max(1) as f64)
    }

    #[test]
    fn issue_24_bursty_losses_keep_their_share_and_come_in_runs_of_the_asked_length() {
        let bernoulli = Sensing {
            loss: 0.3,
            ..Sensing::default()
        };
        let steps = 200_000;
        let (share, run) = losses(bernoulli, steps);
        // Independent losses: runs of 1 / (1 − loss) on average.
        assert!((share - 0.3).abs() < 0.01, "{share}");
        assert!((run - 1.0 / 0.7).abs() < 0.05, "{run}");
        for burst in [5.0, 40.0] {
            let (share, run) = losses(
                Sensing {
                    loss_burst_steps: burst,
                    ..bernoulli
                },
                steps,
            );
            assert!((share - 0.3).abs() < 0.03, "{burst}: {share}");
            assert!((run / burst - 1.0).abs() < 0.1, "{burst}: runs of {run}");
        }
    }

    #[test]
    fn noise_has_the_asked_spread_and_no_bias() {
        let mut p = Perception::new(
            Sensing {
                noise_sd_m: 2.0,
                ..Sensing::default()
            },
            2,
            3,
            RobotId::FIRST,
            0,
        );
        let mut out = Gathered::default();
        let two = RobotId::from_index(1);
        let n = 20_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for k in 0..n {
            let seen = p.perceive(k, Position::origin(), [(two, at(10.0, 0.0))], &mut out);
            let e = seen.positions()[0].x - 10.0;
            sum += e;
            sum_sq += e * e;
        }
        let mean = sum / n as f64;
        let sd = (sum_sq / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((sd - 2.0).abs() < 0.05, "sd {sd}");
    }

    #[test]
    fn the_same_seed_perceives_the_same_and_another_robot_differently() {
        let s = Sensing {
            noise_sd_m: 1.0,
            loss: 0.2,
            ..Sensing::default()
        };
        let run = |me: RobotId| {
            let mut p = Perception::new(s, 3, 11, me, 0);
            let mut out = Gathered::default();
            (0..50)
                .flat_map(|k| {
                    p.perceive(k, Position::origin(), peers(k), &mut out)
                        .positions()
                        .to_vec()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(RobotId::FIRST), run(RobotId::FIRST));
        assert_ne!(run(RobotId::FIRST), run(RobotId::from_index(1)));
    }
}
