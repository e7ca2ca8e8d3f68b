//! The switched social potential of Article 3 (chapter 4, code C.1): behaviour selection with
//! priority repulsion > attraction > free action (eq. 4.13) and the desired position each implies.

use crate::model::controller::{Velocity, track};
use crate::model::geometry::{Displacement, Position, distance};
use crate::model::mode::CenterMode;
use crate::model::params::ModelParams;
use crate::model::rng::Mt19937;
use crate::model::state::{Behaviour, Command, Pose};

/// Distances from one robot to its nearest and farthest peer at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// Nearest peer, metres.
    pub nearest: f64,
    /// Farthest peer, metres.
    pub farthest: f64,
}

impl Separation {
    /// The nearest and farthest of `peers` from `me`; `None` without peers. Distances are the
    /// model's own [`distance`], so a report or a monitor that recomputes separations from poses
    /// gets the numbers a run computed, to the bit.
    pub fn scan(me: Position, peers: impl IntoIterator<Item = Position>) -> Option<Self> {
        let mut scan = SeparationScan::default();
        for peer in peers {
            scan.add(distance(me, peer));
        }
        scan.finish()
    }
}

/// The running nearest/farthest of a scan over peer distances: the one place separations are
/// accumulated, shared by behaviour selection and every recomputation from poses.
#[derive(Clone, Copy, Debug)]
pub struct SeparationScan {
    nearest: f64,
    farthest: f64,
}

impl Default for SeparationScan {
    fn default() -> Self {
        Self {
            nearest: f64::INFINITY,
            farthest: f64::NEG_INFINITY,
        }
    }
}

impl SeparationScan {
    /// Adds one peer at distance `r`, metres. A NaN distance is passed over, as `f64::min` would.
    #[inline]
    pub fn add(&mut self, r: f64) {
        // Neither accumulator is ever NaN, so a comparison is `f64::min` and `f64::max` here, in
        // one instruction instead of four.
        self.nearest = if r < self.nearest { r } else { self.nearest };
        self.farthest = if r > self.farthest { r } else { self.farthest };
    }

    /// Adds peers at distances `rs`, metres; the same as adding each, since the smallest and the
    /// largest of a set do not depend on the order they are looked at in.
    pub fn add_all(&mut self, rs: &[f64]) {
        // Four scans side by side: one alone waits on its own comparison at every distance.
        let mut lanes = [Self::default(); 4];
        let mut chunks = rs.chunks_exact(4);
        for c in &mut chunks {
            for (lane, &r) in lanes.iter_mut().zip(c) {
                lane.add(r);
            }
        }
        for &r in chunks.remainder() {
            self.add(r);
        }
        for lane in lanes {
            self.nearest = if lane.nearest < self.nearest {
                lane.nearest
            } else {
                self.nearest
            };
            self.farthest = if lane.farthest > self.farthest {
                lane.farthest
            } else {
                self.farthest
            };
        }
    }

    /// The separation, if any peer was added.
    pub fn finish(self) -> Option<Separation> {
        (self.farthest >= self.nearest).then_some(Separation {
            nearest: self.nearest,
            farthest: self.farthest,
        })
    }
}

/// Repulsion and attraction subswarms of one robot: their centres and sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subswarms {
    /// Centre of the peers within `r_rep` (meaningful when `n_rep > 0`).
    pub rep: Position,
    /// Number of peers within `r_rep`.
    pub n_rep: u32,
    /// Centre of the peers at or beyond `r_att` (meaningful when `n_att > 0`).
    pub att: Position,
    /// Number of peers at or beyond `r_att`.
    pub n_att: u32,
    /// Sum of the positions of the peers within `r_rep` (no self term, whatever the centre
    /// convention): what the additive law sums over.
    pub rep_sum: Position,
    /// Sum of the positions of the peers at or beyond `r_att`.
    pub att_sum: Position,
    /// Nearest and farthest peer; `None` without peers.
    pub separation: Option<Separation>,
}

pub use crate::model::neighbours::{Neighbour, Peers, Seen};

/// Classifies the peers of a robot at `me` (peers in id order, as the original loops over them),
/// measuring each: for a one-off classification (tests, reports).
pub fn subswarms(
    p: &ModelParams,
    me: Pose,
    peers: impl IntoIterator<Item = Position>,
) -> Subswarms {
    let positions: Vec<Position> = peers.into_iter().collect();
    let ids: Vec<_> = crate::model::id::RobotId::all(positions.len()).collect();
    let headings = vec![0.0; positions.len()];
    let seen = Seen::new(&ids, &positions, &headings);
    let mut scratch = Vec::new();
    subswarms_of(p, me, Peers::measure(me.position(), seen, &mut scratch))
}

/// The subswarms of a robot at `me` among `peers`.
pub fn subswarms_of(p: &ModelParams, me: Pose, peers: Peers<'_>) -> Subswarms {
    // C.1 starts both sums at the robot's own position and divides by the peer count; the
    // equations' mean of the peers starts from zero (docs/ORIGINAL.md §2).
    let (x0, y0) = match p.center {
        CenterMode::Dissertation => (me.x, me.y),
        CenterMode::Peers => (0.0, 0.0),
    };
    let (mut rx, mut ry, mut ax, mut ay) = (x0, y0, x0, y0);
    let (mut n_rep, mut n_att) = (0u32, 0u32);
    let (mut rep_sum, mut att_sum) = (Position::origin(), Position::origin());
    let mut scan = SeparationScan::default();
    for (positions, distances) in peers.positions() {
        scan.add_all(distances);
        for (peer, &r) in positions.iter().zip(distances) {
            // Without a branch: a peer outside a subswarm adds −0, which leaves every sum as it
            // was, to the bit (even a −0 or a NaN), and a swarm's peers fall on either side of
            // the radii too irregularly for a branch to be predicted.
            let (rep, att) = (r <= p.gains.r_rep, r >= p.gains.r_att);
            let (xr, yr) = (or_minus_zero(peer.x, rep), or_minus_zero(peer.y, rep));
            let (xa, ya) = (or_minus_zero(peer.x, att), or_minus_zero(peer.y, att));
            rx += xr;
            ry += yr;
            rep_sum.x += xr;
            rep_sum.y += yr;
            n_rep += u32::from(rep);
            ax += xa;
            ay += ya;
            att_sum.x += xa;
            att_sum.y += ya;
            n_att += u32::from(att);
        }
    }
    let mean = |sx: f64, sy: f64, n: u32| {
        if n > 0 {
            Position::new(sx / f64::from(n), sy / f64::from(n))
        } else {
            Position::new(sx, sy)
        }
    };
    let separation = scan.finish();
    Subswarms {
        rep: mean(rx, ry, n_rep),
        n_rep,
        att: mean(ax, ay, n_att),
        n_att,
        rep_sum,
        att_sum,
        separation,
    }
}

/// `v` if `keep`, else −0 (the one double whose sum with any other is that other), by masking
/// bits: the compiler turns a plain `if` back into the branch it is meant to avoid.
#[inline]
fn or_minus_zero(v: f64, keep: bool) -> f64 {
    const MINUS_ZERO: u64 = 1 << 63;
    let mask = u64::from(keep).wrapping_neg();
    f64::from_bits((v.to_bits() & mask) | (MINUS_ZERO & !mask))
}

/// Four draws per free-action step, in the original's order: `|Δx|`, `|Δy|`, sign of Δx, sign
/// of Δy.
pub fn free_delta(k_random: f64, rng: &mut Mt19937) -> Displacement {
    let mut dx = k_random * rng.next_f64();
    let mut dy = k_random * rng.next_f64();
    if rng.next_f64() < 0.5 {
        dx = -dx;
    }
    if rng.next_f64() < 0.5 {
        dy = -dy;
    }
    Displacement::new(dx, dy)
}

/// The switched potential's choice for a robot at `me` (eq. 4.13: repulsion > attraction > free
/// action) and its tracking vector `x − x_d` (eq. 4.15 in repulsion, the attraction centre, the
/// random step of free action), which a control law drives to zero.
pub fn target(
    p: &ModelParams,
    me: Pose,
    s: &Subswarms,
    rng: &mut Mt19937,
) -> (Behaviour, f64, f64) {
    if s.n_rep > 0 {
        // Eq. 4.15: desired position x + (K3/K1)(x − x̄_rep).
        let xd = me.x + (p.gains.k3 / p.gains.k1) * (me.x - s.rep.x);
        let yd = me.y + (p.gains.k3 / p.gains.k1) * (me.y - s.rep.y);
        (Behaviour::Repulsion, me.x - xd, me.y - yd)
    } else if s.n_att > 0 {
        (Behaviour::Attraction, me.x - s.att.x, me.y - s.att.y)
    } else {
        free_action(p, rng)
    }
}

/// Free action: the tracking vector `x − x_d` is the random step itself (the target is
/// `x − Δ`).
pub fn free_action(p: &ModelParams, rng: &mut Mt19937) -> (Behaviour, f64, f64) {
    let d = free_delta(p.gains.k_random, rng);
    (Behaviour::Free, d.x, d.y)
}

/// Lee's tracking controller (eq. 4.5) on the tracking vector `(ex, ey)`, as `behaviour`.
pub fn steer(p: &ModelParams, me: Pose, (behaviour, ex, ey): (Behaviour, f64, f64)) -> Command {
    let Velocity { v, omega } = track(p.gains.k1, p.gains.k2, me.theta, ex, ey);
    Command {
        behaviour,
        v,
        omega,
    }
}

/// Selects the behaviour (eq. 4.13) and the command for a robot at `me`: the dissertation's law.
pub fn decide(p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937) -> Command {
    steer(p, me, target(p, me, s, rng))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::controller::norm;
    use crate::model::geometry::position;
    use crate::run::preset;

    fn params() -> ModelParams {
        ModelParams::from(&preset::by_name("flock-2d").unwrap())
    }

    fn me_at(x: f64, y: f64) -> Pose {
        Pose { x, y, theta: 0.0 }
    }

    #[test]
    fn repulsion_target_lies_away_from_the_subswarm_centre() {
        let p = ModelParams {
            center: CenterMode::Peers,
            ..params()
        };
        let me = me_at(0.0, 0.0);
        let s = subswarms(&p, me, [position(5.0, 0.0), position(20.0, 0.0)]);
        assert_eq!((s.n_rep, s.n_att), (1, 0));
        let xd = me.x + (p.gains.k3 / p.gains.k1) * (me.x - s.rep.x);
        assert!(
            xd < me.x,
            "repulsion target {xd} must be on the far side of the peer at +5"
        );
        let c = decide(&p, me, &s, &mut Mt19937::dissertation(1));
        assert_eq!(c.behaviour, Behaviour::Repulsion);
    }

    #[test]
    fn attraction_target_is_the_centre_of_the_far_peers() {
        let p = ModelParams {
            center: CenterMode::Peers,
            ..params()
        };
        let s = subswarms(
            &p,
            me_at(0.0, 0.0),
            [
                position(30.0, 0.0),
                position(0.0, 40.0),
                position(20.0, 0.0),
            ],
        );
        assert_eq!((s.n_rep, s.n_att), (0, 2));
        assert_eq!(s.att, position(15.0, 20.0));
        let c = decide(&p, me_at(0.0, 0.0), &s, &mut Mt19937::dissertation(1));
        assert_eq!(c.behaviour, Behaviour::Attraction);
    }

    #[test]
    fn moving_along_the_command_approaches_the_attraction_centre() {
        let p = params();
        let mut me = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let peer = [position(40.0, 0.0)];
        let d0 = 40.0;
        for _ in 0..200 {
            let s = subswarms(&p, me, peer);
            let c = decide(&p, me, &s, &mut Mt19937::dissertation(1));
            me = crate::model::kinematics::step_heading_first(
                me,
                Velocity {
                    v: c.v,
                    omega: c.omega,
                },
                p.dt_s,
            );
        }
        assert!(
            norm(40.0 - me.x, -me.y) < d0 - 5.0,
            "robot at {me:?} did not approach"
        );
    }

    #[test]
    fn repulsion_wins_over_attraction() {
        let p = params();
        let s = subswarms(
            &p,
            me_at(0.0, 0.0),
            [position(1.0, 0.0), position(100.0, 0.0)],
        );
        assert_eq!((s.n_rep, s.n_att), (1, 1));
        assert_eq!(
            decide(&p, me_at(0.0, 0.0), &s, &mut Mt19937::dissertation(1)).behaviour,
            Behaviour::Repulsion
        );
    }

    #[test]
    fn free_action_between_the_radii_draws_four_numbers() {
        let p = params();
        let s = subswarms(&p, me_at(0.0, 0.0), [position(20.0, 0.0)]);
        let mut rng = Mt19937::dissertation(3);
        let c = decide(&p, me_at(0.0, 0.0), &s, &mut rng);
        assert_eq!(c.behaviour, Behaviour::Free);
        let mut fresh = Mt19937::dissertation(3);
        for _ in 0..4 {
            fresh.next_f64();
        }
        assert_eq!(rng.next_u32(), fresh.next_u32());
    }

    #[test]
    fn radii_are_inclusive_as_in_the_original() {
        let p = params();
        let s = subswarms(
            &p,
            me_at(0.0, 0.0),
            [position(15.0, 0.0), position(25.0, 0.0)],
        );
        assert_eq!((s.n_rep, s.n_att), (1, 1));
    }

    #[test]
    fn a_scan_of_a_slice_is_the_scan_of_each_distance() {
        let rs: Vec<f64> = (0..23)
            .map(|i| match i {
                5 => f64::NAN,
                17 => f64::INFINITY,
                _ => (f64::from(i) * 7.3).sin().abs() * 40.0,
            })
            .collect();
        for len in 0..rs.len() {
            let (mut one, mut all) = (SeparationScan::default(), SeparationScan::default());
            for &r in &rs[..len] {
                one.add(r);
            }
            all.add_all(&rs[..len]);
            assert_eq!(one.finish(), all.finish(), "{len} distances");
        }
    }

    #[test]
    fn dissertation_centre_counts_the_robot_itself() {
        let p = params();
        let s = subswarms(&p, me_at(2.0, 0.0), [position(10.0, 0.0)]);
        // (x_i + x_k) / M with M = 1.
        assert_eq!(s.rep, position(12.0, 0.0));
    }
}
