//! Reynolds' boids (*Flocks, herds and schools*, SIGGRAPH 1987) as a control law of the swarm,
//! written as a user would, outside the model: one [`ControlLaw`], which the `swarm-boids`
//! binary runs as a robot process (`swarm-boids --swarm S --id I`) and in-process
//! (`swarm-boids simulate`).
//!
//! Each boid steers by three rules, over the peers it perceives within its neighbourhood:
//! *separation* away from the peers closer than `r_rep`, *alignment* with their mean heading,
//! and *cohesion* towards their centre. The three are summed into one point that the tracking
//! controller steers to (eq. 4.5). With no neighbour, a boid flies straight on.

use swarm_agent::{ControlLaw, Decision, Situation};
use swarm_common::model::rng::Mt19937;
use swarm_common::model::state::Behaviour;

/// The boids law and its weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boids {
    /// The neighbourhood's radius, in units of `r_att`.
    pub reach: f64,
    /// Weight of separation.
    pub separation: f64,
    /// Weight of alignment.
    pub alignment: f64,
    /// Weight of cohesion.
    pub cohesion: f64,
}

impl Default for Boids {
    fn default() -> Self {
        Self {
            reach: 2.0,
            separation: 1.5,
            alignment: 1.0,
            cohesion: 0.5,
        }
    }
}

impl ControlLaw for Boids {
    fn name(&self) -> &'static str {
        "boids"
    }

    fn decide(&self, at: &Situation<'_>, _rng: &mut Mt19937) -> Decision {
        let (p, me) = (at.params, at.me.pose);
        let (mut sep, mut head, mut centre) = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0));
        let (mut n, mut crowded) = (0.0, false);
        for q in at
            .peers
            .iter()
            .filter(|q| q.distance <= self.reach * p.gains.r_att)
        {
            n += 1.0;
            centre = (centre.0 + q.position.x, centre.1 + q.position.y);
            head = (head.0 + q.heading.cos(), head.1 + q.heading.sin());
            if q.distance < p.gains.r_rep && q.distance > 0.0 {
                // Away from the peer, harder the closer it is: r_rep/d − 1 of its offset.
                let push = p.gains.r_rep / q.distance - 1.0;
                sep = (
                    sep.0 + push * (me.x - q.position.x),
                    sep.1 + push * (me.y - q.position.y),
                );
                crowded = true;
            }
        }
        if n == 0.0 {
            // Straight on: a point one r_rep ahead.
            return Decision::Target {
                behaviour: Behaviour::Free,
                x: me.x + p.gains.r_rep * me.theta.cos(),
                y: me.y + p.gains.r_rep * me.theta.sin(),
            };
        }
        // Alignment: one r_rep along the neighbours' mean heading (zero if they cancel out).
        let norm = head.0.hypot(head.1);
        let align = if norm > 0.0 {
            (p.gains.r_rep * head.0 / norm, p.gains.r_rep * head.1 / norm)
        } else {
            (0.0, 0.0)
        };
        let cohere = (centre.0 / n - me.x, centre.1 / n - me.y);
        let w = self;
        Decision::Target {
            behaviour: if crowded {
                Behaviour::Repulsion
            } else {
                Behaviour::Attraction
            },
            x: me.x + w.separation * sep.0 + w.alignment * align.0 + w.cohesion * cohere.0,
            y: me.y + w.separation * sep.1 + w.alignment * align.1 + w.cohesion * cohere.1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use swarm_common::run::preset;
    use swarm_common::run::sim::Simulation;

    fn run(cfg: &swarm_common::run::config::Config) -> Simulation {
        let mut sim = Simulation::with_law(cfg, Arc::new(Boids::default())).unwrap();
        sim.run_with(|_| {});
        sim
    }

    #[test]
    fn boids_are_deterministic_and_not_lee() {
        let mut cfg = preset::by_name(preset::DEFAULT).unwrap();
        cfg.set_robot_count(8).unwrap();
        cfg.steps = 400;
        let (a, b) = (run(&cfg), run(&cfg));
        assert_eq!(a.digest(), b.digest());
        assert_eq!(a.user_law_name(), Some("boids"));
        let mut lee = Simulation::new(&cfg).unwrap();
        lee.run_with(|_| {});
        assert_ne!(a.digest(), lee.digest());
        assert!(a.robots().iter().all(|r| r.pose.is_finite()));
    }

    #[test]
    fn a_lone_boid_flies_straight_on() {
        let mut cfg = preset::by_name(preset::DEFAULT).unwrap();
        cfg.set_robot_count(1).unwrap();
        cfg.steps = 100;
        let start = cfg.robots[0].clone();
        let sim = run(&cfg);
        let end = sim.robots()[0].pose;
        assert!((end.theta - start.theta).abs() < 1e-12, "{end:?}");
        assert!(end.x != start.x || end.y != start.y, "it moved");
    }

    #[test]
    fn a_law_for_flocks_refuses_another_model() {
        let cfg = preset::by_name("pair-1a").unwrap();
        let e = Simulation::with_law(&cfg, Arc::new(Boids::default())).unwrap_err();
        assert!(e.contains("'boids' steers a flock"), "{e}");
    }
}
