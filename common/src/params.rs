//! The parameters one robot's step needs, cut from a [`Config`] once per run.

use crate::config::{CenterMode, Config, Model};
use crate::law::{Law, LinearSchedule};
use crate::schedule::Schedule;

/// Everything [`crate::step::step_robot`] reads: small, `Copy`, the same in every process.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    /// The model.
    pub model: Model,
    /// Subswarm centre convention.
    pub center: CenterMode,
    /// Integration step, seconds.
    pub dt_s: f64,
    /// Steps between two samples of the sample-and-hold.
    pub hold_steps: u64,
    /// Gains.
    pub k1: f64,
    /// Heading gain.
    pub k2: f64,
    /// Repulsion gain.
    pub k3: f64,
    /// Free-action step bound per axis, metres.
    pub k_random: f64,
    /// Repulsion radius, metres.
    pub r_rep: f64,
    /// Attraction radius, metres.
    pub r_att: f64,
    /// Pair model desired separation, metres.
    pub r_desired: f64,
    /// Pair model tolerance / APF goal precision, metres.
    pub epsilon: f64,
    /// Largest linear speed, m/s (0: unlimited).
    pub v_max: f64,
    /// Largest turn rate, rad/s (0: unlimited).
    pub omega_max: f64,
    /// Distance between the wheels, metres (the wheel model; 0: none).
    pub wheel_base_m: f64,
    /// Largest speed of either wheel, m/s (0: no wheel model).
    pub wheel_speed_max: f64,
    /// Time constant of the first-order velocity response, seconds (0: instant).
    pub tau_s: f64,
    /// Largest linear acceleration, m/s² (0: unlimited).
    pub a_max: f64,
    /// Largest angular acceleration, rad/s² (0: unlimited).
    pub alpha_max: f64,
    /// The control law (flock model).
    pub law: Law,
    /// The linear law's gains per behaviour.
    pub linear: LinearSchedule,
    /// K1, K2, K3, `r_rep` and `r_att` per behaviour (flock); `None` where none is scheduled,
    /// so that a step without a schedule asks one question.
    pub schedule: Option<Schedule>,
}

impl From<&Config> for ModelParams {
    fn from(c: &Config) -> Self {
        Self {
            model: c.model,
            center: c.center,
            dt_s: c.dt_s,
            hold_steps: c.hold_steps(),
            k1: c.k1,
            k2: c.k2,
            k3: c.k3,
            k_random: c.k_random,
            r_rep: c.r_rep,
            r_att: c.r_att,
            r_desired: c.r_desired,
            epsilon: c.epsilon,
            v_max: c.v_max,
            omega_max: c.omega_max,
            wheel_base_m: c.wheel_base_m,
            wheel_speed_max: c.wheel_speed_max,
            tau_s: c.tau_s,
            a_max: c.a_max,
            alpha_max: c.alpha_max,
            law: c.controller,
            linear: c.linear,
            schedule: (!c.schedule.is_empty()).then_some(c.schedule),
        }
    }
}
