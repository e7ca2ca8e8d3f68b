//! The robot's body between the command and the motion: what a real differential-drive robot
//! can do with the velocity its controller asks for. The dissertation's robots are pure
//! kinematics, which is every limit here at 0 (its §5.1 asks for "a true dynamic model").
//!
//! In order: the command is saturated at `v_max` (m/s) and `omega_max` (rad/s); then, with a
//! wheel model, each wheel's speed `v ± ω b/2` (`b` = `wheel_base_m`) is held within
//! `wheel_speed_max` (m/s) by scaling both wheels alike, which keeps the path's curvature; then
//! a first-order response with time constant `tau_s` moves the driven velocity towards that
//! target, `u ← u + (1 − e^{−T/τ}) (u* − u)`, the exact discretisation of `τ u̇ = u* − u` over
//! a step `T`, stable for any `τ`; last, the driven speed and turn rate change by at most
//! `a_max·T` and `alpha_max·T` from the step before (a body with inertia and motors of bounded
//! torque: the first "true dynamic model" §5.1 asks for).

use crate::model::controller::Velocity;
use crate::model::params::ModelParams;

/// The velocity the robot drives this step, given what its controller asked for and what it
/// drove the step before.
pub fn drive(p: &ModelParams, asked: Velocity, before: Velocity) -> Velocity {
    let mut u = Velocity {
        v: saturate(asked.v, p.v_max),
        omega: saturate(asked.omega, p.omega_max),
    };
    if p.wheel_speed_max > 0.0 {
        let half = 0.5 * p.wheel_base_m * u.omega;
        let fastest = (u.v + half).abs().max((u.v - half).abs());
        if fastest > p.wheel_speed_max {
            let scale = p.wheel_speed_max / fastest;
            u.v *= scale;
            u.omega *= scale;
        }
    }
    if p.tau_s > 0.0 {
        let a = 1.0 - (-p.dt_s / p.tau_s).exp();
        u.v = before.v + a * (u.v - before.v);
        u.omega = before.omega + a * (u.omega - before.omega);
    }
    if p.a_max > 0.0 {
        let most = p.a_max * p.dt_s;
        u.v = u.v.clamp(before.v - most, before.v + most);
    }
    if p.alpha_max > 0.0 {
        let most = p.alpha_max * p.dt_s;
        u.omega = u.omega.clamp(before.omega - most, before.omega + most);
    }
    u
}

/// `x` limited to `[-limit, limit]`; a limit of 0 is none.
fn saturate(x: f64, limit: f64) -> f64 {
    if limit > 0.0 {
        x.clamp(-limit, limit)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ModelParams {
        ModelParams::from(&crate::run::preset::by_name("flock-2d").unwrap())
    }

    const ASKED: Velocity = Velocity {
        v: 30.0,
        omega: -8.0,
    };
    const REST: Velocity = Velocity { v: 0.0, omega: 0.0 };

    #[test]
    fn without_limits_the_robot_drives_what_it_is_asked_to_the_bit() {
        assert_eq!(drive(&params(), ASKED, REST), ASKED);
    }

    #[test]
    fn no_wheel_turns_faster_than_its_limit_and_the_curvature_stays() {
        let p = ModelParams {
            wheel_base_m: 0.5,
            wheel_speed_max: 2.0,
            ..params()
        };
        let u = drive(&p, ASKED, REST);
        let (right, left) = (u.v + 0.25 * u.omega, u.v - 0.25 * u.omega);
        assert!((right.abs().max(left.abs()) - 2.0).abs() < 1e-12, "{u:?}");
        assert!((u.omega / u.v - ASKED.omega / ASKED.v).abs() < 1e-12);
    }

    #[test]
    fn the_driven_velocity_changes_no_faster_than_the_accelerations_allow() {
        let p = ModelParams {
            a_max: 5.0,
            alpha_max: 20.0,
            ..params()
        };
        // 0.05 m/s and 0.2 rad/s a step of 0.01 s, towards the command, and no further.
        let mut u = REST;
        for k in 1..=10 {
            u = drive(&p, ASKED, u);
            assert!((u.v - 0.05 * f64::from(k)).abs() < 1e-12, "{u:?}");
            assert!((u.omega + 0.2 * f64::from(k)).abs() < 1e-12, "{u:?}");
        }
        // A command within reach is driven as asked.
        let near = Velocity {
            v: u.v + 0.01,
            omega: u.omega,
        };
        assert_eq!(drive(&p, near, u), near);
    }

    #[test]
    fn a_first_order_response_reaches_63_percent_after_one_time_constant() {
        let p = ModelParams {
            tau_s: 0.1,
            ..params()
        };
        let mut u = REST;
        for _ in 0..10 {
            u = drive(&p, ASKED, u);
        }
        let reached = u.v / ASKED.v;
        assert!((reached - (1.0 - (-1f64).exp())).abs() < 1e-9, "{reached}");
    }
}
