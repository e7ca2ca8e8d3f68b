//! Article 2 (chapter 3, codes B.1 and B.2): artificial potential functions implemented by the
//! tracking controller. Each start has an *ideal* point that follows the potential's gradient
//! exactly and an *actual* robot driven by the tracking controller toward the equivalent goal.

use crate::model::controller::{Velocity, cube, norm, track};
use crate::model::mode::Model;
use crate::model::params::ModelParams;
use crate::model::state::{Behaviour, Command, Pose};

/// The actual robot's behaviour and command toward the goal at the origin.
pub fn decide(p: &ModelParams, me: Pose) -> Command {
    if p.model == Model::ApfAttract {
        // B.1: converge while farther than ε from the goal, else track its own position.
        let (behaviour, xd, yd) = if norm(me.x - 0.0, me.y - 0.0) > p.epsilon {
            (Behaviour::Attraction, 0.0, 0.0)
        } else {
            (Behaviour::Free, me.x, me.y)
        };
        let Velocity { v, omega } = track(p.gains.k1, p.gains.k2, me.theta, me.x - xd, me.y - yd);
        return Command {
            behaviour,
            v,
            omega,
        };
    }
    // B.2: inside r_rep, track the effective position x − (K3/K1) f3 (x − x_d).
    let r = norm(me.x - 0.0, me.y - 0.0);
    if r < p.gains.r_rep {
        let f3 = (1.0 / p.gains.r_rep - 1.0 / r) * (1.0 / cube(r));
        let ex = me.x - (me.x - (p.gains.k3 / p.gains.k1) * f3 * (me.x - 0.0));
        let ey = me.y - (me.y - (p.gains.k3 / p.gains.k1) * f3 * (me.y - 0.0));
        let Velocity { v, omega } = track(p.gains.k1, p.gains.k2, me.theta, ex, ey);
        Command {
            behaviour: Behaviour::Repulsion,
            v,
            omega,
        }
    } else {
        Command {
            behaviour: Behaviour::Free,
            v: 0.0,
            omega: 0.0,
        }
    }
}

/// One step of the ideal point: it moves exactly along the potential's negative gradient and
/// its heading is the direction of the goal vector, as B.1/B.2 store it.
pub fn step_ideal(p: &ModelParams, me: Pose) -> Pose {
    let (dx, dy, heading) = match p.model {
        Model::ApfAttract => {
            let (xd, yd) = if norm(me.x - 0.0, me.y - 0.0) > p.epsilon {
                (0.0, 0.0)
            } else {
                (me.x, me.y)
            };
            let (gx, gy) = (me.x - xd, me.y - yd);
            let r = norm(gx, gy);
            let heading = gy.atan2(gx);
            let v = -p.gains.k1 * r;
            (v * heading.cos(), v * heading.sin(), heading)
        }
        _ => {
            if norm(me.x - 0.0, me.y - 0.0) < p.gains.r_rep {
                let (gx, gy) = (me.x - 0.0, me.y - 0.0);
                let r = norm(gx, gy);
                let heading = gy.atan2(gx);
                let f3 = (1.0 / p.gains.r_rep - 1.0 / r) * (1.0 / cube(r));
                let v = -p.gains.k3 * f3 * r;
                (v * heading.cos(), v * heading.sin(), heading)
            } else {
                (0.0, 0.0, 0.0)
            }
        }
    };
    Pose {
        x: me.x + dx * p.dt_s,
        y: me.y + dy * p.dt_s,
        theta: heading,
    }
}

/// Code B.3's repulsive function `f3(r) = −K3 (1/r0 − 1/r) / r³` for the `f3` curve (Fig. 3.3).
pub fn f3_curve(k3: f64, r_rep: f64, r: f64) -> f64 {
    -k3 * (1.0 / r_rep - 1.0 / r) * (1.0 / cube(r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::preset;

    #[test]
    fn ideal_attraction_decays_exponentially_toward_the_goal() {
        let p = ModelParams::from(&preset::by_name("apf-attract").unwrap());
        let mut q = Pose {
            x: 1000.0,
            y: 0.0,
            theta: 0.0,
        };
        for _ in 0..1000 {
            q = step_ideal(&p, q);
        }
        // dx/dt = −K1 x: after 1 s at K1 = 1 the point is at 1000 (1 − T)^1000 ≈ 1000/e.
        let expect = 1000.0 * (1.0f64 - 0.001).powi(1000);
        assert!((q.x - expect).abs() < 1e-6, "{}", q.x);
    }

    #[test]
    fn repulsion_pushes_the_ideal_point_outward_until_r_rep() {
        let p = ModelParams::from(&preset::by_name("apf-repulse").unwrap());
        let mut q = Pose {
            x: 1.0,
            y: 0.0,
            theta: 0.0,
        };
        for _ in 0..10_000 {
            q = step_ideal(&p, q);
        }
        assert!(q.x > 1.0 && q.x <= p.gains.r_rep + 1e-9, "{}", q.x);
    }
}
