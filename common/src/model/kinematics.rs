//! Unicycle kinematics `ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω` (eq. 2.5 / 4.3), explicit Euler.
//!
//! The two original programs step in different orders and both are kept: code C.1 steps θ first
//! and moves along the new heading; codes A.1, B.1 and B.2 move along the old heading.

use crate::model::controller::Velocity;
use crate::model::state::Pose;

/// Code C.1: `θ' = θ + ωT`, then `x' = x + v cos θ' T`.
#[inline]
pub fn step_heading_first(p: Pose, u: Velocity, dt_s: f64) -> Pose {
    let theta = p.theta + u.omega * dt_s;
    let dx = u.v * theta.cos();
    let dy = u.v * theta.sin();
    Pose {
        x: p.x + dx * dt_s,
        y: p.y + dy * dt_s,
        theta,
    }
}

/// Codes A.1/B.1/B.2: `x' = x + v cos θ T`, then `θ' = θ + ωT`.
#[inline]
pub fn step_heading_last(p: Pose, u: Velocity, dt_s: f64) -> Pose {
    let dx = u.v * p.theta.cos();
    let dy = u.v * p.theta.sin();
    Pose {
        x: p.x + dx * dt_s,
        y: p.y + dy * dt_s,
        theta: p.theta + u.omega * dt_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_at_constant_speed() {
        let mut p = Pose::default();
        for _ in 0..100 {
            p = step_heading_last(p, Velocity { v: 1.0, omega: 0.0 }, 0.01);
        }
        assert!((p.x - 1.0).abs() < 1e-12 && p.y == 0.0);
    }

    #[test]
    fn the_two_orders_differ_only_when_turning() {
        let p = Pose {
            x: 1.0,
            y: 2.0,
            theta: 0.3,
        };
        let straight = Velocity { v: 2.0, omega: 0.0 };
        assert_eq!(
            step_heading_first(p, straight, 0.01),
            step_heading_last(p, straight, 0.01)
        );
        let turn = Velocity { v: 2.0, omega: 1.0 };
        assert_ne!(
            step_heading_first(p, turn, 0.01),
            step_heading_last(p, turn, 0.01)
        );
    }
}
