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

use crate::config::ConfigError;
use crate::geometry::{Position, distance};
use crate::id::{IdVec, RobotId};
use crate::rng::Mt19937;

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

    /// Checks the table against a run of `steps` steps.
    pub fn validate(&self, steps: u64) -> Result<(), ConfigError> {
        for (name, value) in [
            ("sensing.range_m", self.range_m),
            ("sensing.noise_sd_m", self.noise_sd_m),
            ("sensing.loss", self.loss),
        ] {
            if !value.is_finite() {
                return Err(ConfigError::NotFinite { name, value });
            }
            if value < 0.0 {
                return Err(ConfigError::OutOfRange {
                    name,
                    value,
                    rule: "0 or greater",
                });
            }
        }
        if self.loss >= 1.0 {
            return Err(ConfigError::OutOfRange {
                name: "sensing.loss",
                value: self.loss,
                rule: "below 1 (a robot that never hears a peer has no peer)",
            });
        }
        if self.delay_steps >= steps {
            return Err(ConfigError::OutOfRange {
                name: "sensing.delay_steps",
                value: self.delay_steps as f64,
                rule: "shorter than the run (steps)",
            });
        }
        Ok(())
    }
}

/// The positions one robot has received of one peer, the newest last, as many as the delay
/// needs.
#[derive(Clone, Debug, Default)]
struct Received(VecDeque<(u64, Position)>);

impl Received {
    fn push(&mut self, step: u64, at: Position, keep: usize) {
        self.0.push_back((step, at));
        while self.0.len() > keep {
            self.0.pop_front();
        }
    }

    /// The position of `step`, or the oldest kept (a peer met later than `step`).
    fn at(&self, step: u64) -> Option<Position> {
        self.0
            .iter()
            .find(|(s, _)| *s == step)
            .or_else(|| self.0.front())
            .map(|&(_, p)| p)
    }
}

/// One robot's perception of its peers under a [`Sensing`] table.
#[derive(Clone, Debug)]
pub struct Perception {
    sensing: Sensing,
    rng: Mt19937,
    received: IdVec<Received>,
    /// What the robot last perceived of each peer (the reading a lost one is replaced with).
    last: IdVec<Option<Position>>,
    out: Vec<Position>,
}

impl Perception {
    /// The perception of robot `me` in a swarm of `count`, from step `from` (0, or the tick a
    /// restarted robot rejoined at: its predecessor's memory died with it).
    pub fn new(sensing: Sensing, count: usize, seed: u64, me: RobotId, from: u64) -> Self {
        Self {
            sensing,
            rng: Mt19937::sensing(seed, me, from),
            received: IdVec::from_fn(count, |_| Received::default()),
            last: IdVec::filled(count, None),
            out: Vec::with_capacity(count),
        }
    }

    /// Whether this perception changes anything (else a caller may skip it).
    pub fn is_ideal(&self) -> bool {
        self.sensing.is_ideal()
    }

    /// What the robot at `me` perceives at step `k` of the peers it was given, in their order.
    ///
    /// `peers` are the true positions at step `k`, in ascending id order. Draws, per peer: one
    /// for the loss (when `loss > 0`), then two for the noise (when `noise_sd_m > 0` and the
    /// peer is seen and not lost). A peer out of range is not perceived; a lost one is
    /// perceived where it was last perceived, or not at all if it never was.
    pub fn perceive(
        &mut self,
        k: u64,
        me: Position,
        peers: impl IntoIterator<Item = (RobotId, Position)>,
    ) -> &[Position] {
        let s = self.sensing;
        let keep = usize::try_from(s.delay_steps)
            .unwrap_or(usize::MAX)
            .saturating_add(1);
        self.out.clear();
        for (id, now) in peers {
            let (Some(received), Some(last)) = (self.received.get_mut(id), self.last.get_mut(id))
            else {
                continue;
            };
            received.push(k, now, keep);
            let delayed = received.at(k.saturating_sub(s.delay_steps)).unwrap_or(now);
            let lost = s.loss > 0.0 && self.rng.next_f64() < s.loss;
            if !lost {
                *last = (s.range_m == 0.0 || distance(me, delayed) <= s.range_m).then(|| {
                    if s.noise_sd_m > 0.0 {
                        let (nx, ny) = gaussian_pair(&mut self.rng);
                        Position::new(delayed.x + s.noise_sd_m * nx, delayed.y + s.noise_sd_m * ny)
                    } else {
                        delayed
                    }
                });
            }
            if let Some(p) = *last {
                self.out.push(p);
            }
        }
        &self.out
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
    fn peers(k: u64) -> Vec<(RobotId, Position)> {
        ids(3)
            .skip(1)
            .zip([k as f64, 100.0 + k as f64])
            .map(|(id, x)| (id, Position::new(x, 0.0)))
            .collect()
    }

    #[test]
    fn ideal_sensing_passes_the_true_positions_through() {
        let mut p = perception(Sensing::default());
        let seen = p.perceive(5, Position::origin(), peers(5)).to_vec();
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
        let mut xs = Vec::new();
        for k in 0..6 {
            xs.push(p.perceive(k, Position::origin(), peers(k))[0].x);
        }
        assert_eq!(xs, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0]);
    }

    #[test]
    fn peers_out_of_range_are_not_seen() {
        let mut p = perception(Sensing {
            range_m: 50.0,
            ..Sensing::default()
        });
        assert_eq!(p.perceive(0, Position::origin(), peers(0)).len(), 1);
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
        let two = RobotId::from_index(1);
        let (mut stale, steps) = (0u32, 20_000u64);
        for k in 0..steps {
            let x = p.perceive(k, Position::origin(), [(two, Position::new(k as f64, 0.0))])[0].x;
            assert!(x <= k as f64);
            stale += u32::from(x < k as f64);
        }
        let rate = f64::from(stale) / steps as f64;
        assert!((rate - 0.3).abs() < 0.02, "loss rate {rate}");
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
        let two = RobotId::from_index(1);
        let n = 20_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for k in 0..n {
            let e =
                p.perceive(k, Position::origin(), [(two, Position::new(10.0, 0.0))])[0].x - 10.0;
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
            (0..50)
                .flat_map(|k| p.perceive(k, Position::origin(), peers(k)).to_vec())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(RobotId::FIRST), run(RobotId::FIRST));
        assert_ne!(run(RobotId::FIRST), run(RobotId::from_index(1)));
    }

    #[test]
    fn bad_tables_are_refused_with_their_rule() {
        let bad = [
            Sensing {
                noise_sd_m: -1.0,
                ..Sensing::default()
            },
            Sensing {
                loss: 1.0,
                ..Sensing::default()
            },
            Sensing {
                range_m: f64::NAN,
                ..Sensing::default()
            },
            Sensing {
                delay_steps: 100,
                ..Sensing::default()
            },
        ];
        for s in bad {
            let e = s.validate(100).unwrap_err().to_string();
            assert!(e.starts_with("sensing."), "{e}");
        }
        assert!(Sensing::default().validate(1).is_ok());
    }
}
