//! A linear control law with gain scheduling, the alternative §5.1 proposes to the nonlinear
//! tracking controller: "a linear controller with gain scheduling (of the controller
//! constants)".
//!
//! The target is the one the switched potential picks (eq. 4.15 in repulsion, the attraction
//! centre, the random step of free action). The law is the kinematic position controller of
//! Siegwart, Nourbakhsh and Scaramuzza (*Introduction to Autonomous Mobile Robots*, 2nd ed.,
//! §3.6.2.4), linear in the polar error without a goal heading:
//!
//! `ρ = ‖x_d − x‖` (m), `α = atan2(y_d − y, x_d − x) − θ` wrapped to (−π, π] (rad),
//! `v = k_ρ ρ` (m/s), `ω = k_α α` (rad/s);
//!
//! with the target behind the robot (`|α| > π/2`) it reverses, `v = −k_ρ ρ` and `α` taken from
//! the reversed heading, as Lee's law does through `cos φ`. Strong stability needs `k_ρ > 0` and
//! `k_α > k_ρ`. Each behaviour has its own `(k_ρ, k_α)`; by default `(K1, K2)` in all three.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::{ControlLaw, Decision, Situation};
use crate::model::controller::norm;
use crate::model::params::ModelParams;
use crate::model::potential::{self, Subswarms};
use crate::model::rng::Mt19937;
use crate::model::schedule::LinearGains;
use crate::model::state::{Command, Pose};

/// The linear law.
#[derive(Clone, Copy, Debug)]
pub struct Linear;

impl ControlLaw for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }

    fn decide(&self, at: &Situation<'_>, rng: &mut Mt19937) -> Decision {
        Decision::Command(self.command(at.params, at.me.pose, at.subswarms, rng))
    }
}

impl Linear {
    /// The command for a robot at `me` among the subswarms `s`.
    pub fn command(self, p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937) -> Command {
        // The tracking vector e = x − x_d of each behaviour, as the switched potential sets it.
        let (behaviour, ex, ey) = potential::target(p, me, s, rng);
        let LinearGains { k_rho, k_alpha } = p.linear.gains(behaviour, p.gains.k1, p.gains.k2);
        let rho = norm(ex, ey);
        let alpha = wrap((-ey).atan2(-ex) - me.theta);
        let (v, omega) = if alpha.abs() <= FRAC_PI_2 {
            (k_rho * rho, k_alpha * alpha)
        } else {
            (-k_rho * rho, k_alpha * wrap(alpha + PI))
        };
        Command {
            behaviour,
            v,
            omega,
        }
    }
}

/// `a` wrapped to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w == -PI { PI } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Position;
    use crate::model::state::Behaviour;

    fn params() -> ModelParams {
        ModelParams::from(&crate::run::preset::by_name("flock-2d").unwrap())
    }

    fn attracted_to(x: f64, y: f64) -> Subswarms {
        Subswarms {
            rep: Position::origin(),
            n_rep: 0,
            att: Position::new(x, y),
            n_att: 1,
            rep_sum: Position::origin(),
            att_sum: Position::new(x, y),
            separation: None,
        }
    }

    #[test]
    fn a_target_ahead_is_driven_to_forwards_and_one_behind_backwards() {
        let p = params();
        let mut rng = Mt19937::from_u32(1);
        let me = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let ahead = Linear.command(&p, me, &attracted_to(10.0, 0.0), &mut rng);
        assert_eq!((ahead.v, ahead.omega), (p.gains.k1 * 10.0, 0.0));
        let behind = Linear.command(&p, me, &attracted_to(-10.0, 0.0), &mut rng);
        assert_eq!((behind.v, behind.omega), (-p.gains.k1 * 10.0, 0.0));
        // A target to the left turns the robot left, in proportion to the bearing.
        let left = Linear.command(&p, me, &attracted_to(1.0, 1.0), &mut rng);
        assert!((left.omega - p.gains.k2 * std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn each_behaviour_takes_its_scheduled_gains() {
        let mut p = params();
        p.linear.attraction = Some(LinearGains {
            k_rho: 0.5,
            k_alpha: 3.0,
        });
        let mut rng = Mt19937::from_u32(1);
        let me = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let c = Linear.command(&p, me, &attracted_to(10.0, 0.0), &mut rng);
        assert_eq!(c.v, 5.0);
        assert_eq!(p.linear.gains(Behaviour::Free, 2.0, 10.0).k_rho, 2.0);
    }

    #[test]
    fn wrapping_keeps_bearings_in_the_half_open_circle() {
        for (a, w) in [
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (3.0 * PI, PI),
            (TAU + 0.5, 0.5),
        ] {
            assert!((wrap(a) - w).abs() < 1e-12, "{a} -> {}", wrap(a));
        }
    }
}
