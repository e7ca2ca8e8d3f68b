//! The additive social potential (eqs. 4.8–4.11): every peer contributes its own component, and
//! the components are summed, where the switched potential steers to one subswarm centre.
//!
//! Per peer `k`, eq. 4.9: `ẋ^{i,k} = K3 (x^i − x^k)` inside `r_rep` (repulsive),
//! `−K1 (x^i − x^k)` at or beyond `r_att` (attractive), 0 between (m/s). The resultant desired
//! velocity is the sum over all peers, repulsive and attractive together (eqs. 4.10 and 4.11
//! superposed, as the conclusion of Article 1, §2.12, asks for: components "added up in order to produce a single resultant desired
//! position"). The tracking controller (eq. 4.5) is driven to the position that velocity points
//! at, `x_d = x + ẋ_d / K1` (so that `K1 (x_d − x) = ẋ_d`, as eq. 4.15 is derived). With no
//! component the robot acts freely. The behaviour reported is the dominant priority: repulsion
//! if any peer repels, else attraction, else free action, so BSRT means what it means for Lee.
//!
//! [`AdditiveMean`] is the same superposition of the subswarms' *mean* components,
//! `K3 (x − x̄_rep) − K1 (x − x̄_att)` with the means over the true peers, which is Lemmas 3 and
//! 5's form. With eq. 4.13's priority instead of the superposition (only the repulsive term when
//! a peer repels) it is Lee's law with the equations' centre, term for term: eq. 4.15's target
//! is `x + (K3/K1)(x − x̄_rep)`, attraction's `x̄_att`. So Lee's law, this one and the pure sum
//! each differ from the next in one thing: the priority, then the sum of n peers for their mean.

use super::{ControlLaw, Decision, Situation};
use crate::model::params::ModelParams;
use crate::model::potential::{Subswarms, free_action, steer};
use crate::model::rng::Mt19937;
use crate::model::state::{Behaviour, Command, Pose};

/// The additive law: every peer's component, summed.
#[derive(Clone, Copy, Debug)]
pub struct Additive;

/// The additive law on the subswarms' mean components.
#[derive(Clone, Copy, Debug)]
pub struct AdditiveMean;

impl ControlLaw for AdditiveMean {
    fn name(&self) -> &'static str {
        "additive-mean"
    }

    fn decide(&self, at: &Situation<'_>, rng: &mut Mt19937) -> Decision {
        Decision::Command(superposed(at.params, at.me.pose, at.subswarms, rng, true))
    }
}

impl ControlLaw for Additive {
    fn name(&self) -> &'static str {
        "additive"
    }

    fn decide(&self, at: &Situation<'_>, rng: &mut Mt19937) -> Decision {
        Decision::Command(self.command(at.params, at.me.pose, at.subswarms, rng))
    }
}

impl Additive {
    /// The command for a robot at `me` among the subswarms `s`.
    pub fn command(self, p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937) -> Command {
        superposed(p, me, s, rng, false)
    }
}

/// The superposed components, each subswarm's summed or (`mean`) averaged over its peers.
fn superposed(p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937, mean: bool) -> Command {
    let (nr, na) = (f64::from(s.n_rep), f64::from(s.n_att));
    // Σ_k (x − x^k) = n x − Σ_k x^k over each subswarm; its mean is that over n.
    let of = |n: f64| if mean && n > 0.0 { n } else { 1.0 };
    let (dr, da) = (of(nr), of(na));
    let rep = (
        (nr * me.x - s.rep_sum.x) / dr,
        (nr * me.y - s.rep_sum.y) / dr,
    );
    let att = (
        (na * me.x - s.att_sum.x) / da,
        (na * me.y - s.att_sum.y) / da,
    );
    let chosen = if s.n_rep + s.n_att > 0 {
        let vx = p.gains.k3 * rep.0 - p.gains.k1 * att.0;
        let vy = p.gains.k3 * rep.1 - p.gains.k1 * att.1;
        let behaviour = if s.n_rep > 0 {
            Behaviour::Repulsion
        } else {
            Behaviour::Attraction
        };
        // e = x − x_d = −ẋ_d / K1.
        (behaviour, -vx / p.gains.k1, -vy / p.gains.k1)
    } else {
        free_action(p, rng)
    };
    steer(p, me, chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Position;
    use crate::model::potential::subswarms;

    #[test]
    fn issue_24_the_mean_form_is_lee_s_law_where_one_subswarm_acts_and_differs_where_both_do() {
        let mut cfg = crate::run::preset::by_name("flock-2d").unwrap();
        cfg.center = crate::run::config::CenterMode::Peers;
        let p = ModelParams::from(&cfg);
        let me = Pose {
            x: 1.0,
            y: 2.0,
            theta: 0.3,
        };
        let close = [Position::new(-5.0, 0.0), Position::new(4.0, 9.0)];
        let far = [Position::new(40.0, 1.0), Position::new(-30.0, 20.0)];
        let mut rng = Mt19937::from_u32(3);
        for peers in [&close[..], &far[..]] {
            let s = subswarms(&p, me, peers.iter().copied());
            let lee = crate::model::potential::decide(&p, me, &s, &mut rng);
            let mean = superposed(&p, me, &s, &mut rng, true);
            assert_eq!(lee.behaviour, mean.behaviour);
            assert!((lee.v - mean.v).abs() < 1e-9 && (lee.omega - mean.omega).abs() < 1e-9);
            // The pure sum is n times as strong.
            let sum = Additive.command(&p, me, &s, &mut rng);
            assert!((sum.v - 2.0 * mean.v).abs() < 1e-9, "{} {}", sum.v, mean.v);
        }
        // Both subswarms at once: Lee repels only, the superposition pulls too.
        let both: Vec<Position> = close.iter().chain(&far).copied().collect();
        let s = subswarms(&p, me, both);
        let lee = crate::model::potential::decide(&p, me, &s, &mut rng);
        let mean = superposed(&p, me, &s, &mut rng, true);
        assert_eq!(mean.behaviour, Behaviour::Repulsion);
        assert!((lee.v - mean.v).abs() > 1e-3, "{lee:?} {mean:?}");
    }

    #[test]
    fn two_repelling_peers_push_twice_as_hard_as_one_and_opposite_ones_cancel() {
        let p = ModelParams::from(&crate::run::preset::by_name("flock-2d").unwrap());
        let mut rng = Mt19937::from_u32(1);
        let me = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let one = subswarms(&p, me, [Position::new(-5.0, 0.0)]);
        let two = subswarms(&p, me, [Position::new(-5.0, 0.0), Position::new(-5.0, 0.0)]);
        let (c1, c2) = (
            Additive.command(&p, me, &one, &mut rng),
            Additive.command(&p, me, &two, &mut rng),
        );
        assert_eq!(c1.behaviour, Behaviour::Repulsion);
        assert!((c2.v - 2.0 * c1.v).abs() < 1e-9, "{} vs {}", c2.v, c1.v);
        // Lee steers to the centre of the two, the same as one: the sum is what differs.
        let (l1, l2) = (
            crate::model::potential::decide(&p, me, &one, &mut rng),
            crate::model::potential::decide(&p, me, &two, &mut rng),
        );
        assert!(l2.v < 2.0 * l1.v);
        let balanced = subswarms(&p, me, [Position::new(-5.0, 0.0), Position::new(5.0, 0.0)]);
        let c = Additive.command(&p, me, &balanced, &mut rng);
        assert!(c.v.abs() < 1e-12, "{c:?}");
    }
}
