//! The parameters one robot's step needs, cut from a run's configuration once per run.

use crate::model::gains::{Gains, Scheduled};
use crate::model::mode::{CenterMode, Law, Model};
use crate::model::schedule::{LinearSchedule, Schedule};
use crate::model::state::Behaviour;

/// Everything [`crate::model::step::step_robot`] reads: small, `Copy`, the same in every process.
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
    /// K1, K2, K3, `K_random`, `r_rep` and `r_att`.
    pub gains: Gains,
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

impl ModelParams {
    /// These with `s`'s gains and radii in place of their own, where `s` gives them.
    pub fn override_with(&mut self, s: &Scheduled) {
        self.gains = self.gains.with(s);
    }

    /// These as a robot in `behaviour` uses them under `schedule`.
    #[must_use]
    pub fn scheduled(&self, schedule: &Schedule, behaviour: Behaviour) -> Self {
        let mut p = *self;
        if let Some(s) = schedule.of(behaviour) {
            p.override_with(&s);
        }
        p
    }
}
