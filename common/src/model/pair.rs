//! The two-robot swarm of Article 1 (chapter 2, code A.1): each robot converges to the point at
//! the desired separation `r_d` from its peer, on the line through both, and acts freely once
//! within `ε` of it.

use crate::model::controller::{Velocity, norm, track};
use crate::model::geometry::{Position, distance};
use crate::model::params::ModelParams;
use crate::model::potential::{Separation, free_delta};
use crate::model::rng::Mt19937;
use crate::model::state::{Behaviour, Command, Pose};

/// The behaviour and command of a pair robot at `me` whose peer is at `peer`.
pub fn decide(p: &ModelParams, me: Pose, peer: Position, rng: &mut Mt19937) -> Command {
    let (xk, yk) = (peer.x, peer.y);
    let psi = (me.y - yk).atan2(me.x - xk);
    let xd_conv = xk + p.r_desired * psi.cos();
    let yd_conv = yk + p.r_desired * psi.sin();
    let separation = norm(me.x - xd_conv, me.y - yd_conv);
    let (behaviour, xd, yd) = if separation > p.epsilon {
        (Behaviour::Convergence, xd_conv, yd_conv)
    } else {
        // A.1 adds the random step (target x + Δ), unlike C.1's x − Δ; the difference is
        // computed as written, not simplified, to keep the rounding of the original.
        let d = free_delta(p.gains.k_random, rng);
        (Behaviour::Free, me.x + d.x, me.y + d.y)
    };
    let Velocity { v, omega } = track(p.gains.k1, p.gains.k2, me.theta, me.x - xd, me.y - yd);
    Command {
        behaviour,
        v,
        omega,
    }
}

/// Distance to the peer, for the separation metrics.
pub fn separation(me: Pose, peer: Position) -> Separation {
    let r = distance(me.position(), peer);
    Separation {
        nearest: r,
        farthest: r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::preset;

    #[test]
    fn far_from_the_band_the_robot_converges_and_inside_it_acts_freely() {
        let p = ModelParams::from(&preset::by_name("pair-1c").unwrap());
        let mut rng = Mt19937::dissertation(1);
        let me = Pose {
            x: 10.0,
            y: 0.0,
            theta: 0.0,
        };
        assert_eq!(
            decide(&p, me, Position::origin(), &mut rng).behaviour,
            Behaviour::Convergence
        );
        let in_band = Pose {
            x: 51.0,
            y: 0.0,
            theta: 0.0,
        };
        assert_eq!(
            decide(&p, in_band, Position::origin(), &mut rng).behaviour,
            Behaviour::Free
        );
    }
}
