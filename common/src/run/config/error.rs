//! Why a configuration is refused: one variant per rule, each message naming the value and the
//! rule, so a user reads one line and knows what to change.

use super::{MAX_CONFIG_BYTES, MAX_STEPS};
use crate::usage::number;

/// A configuration that breaks a rule; each message names the value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A preset name that does not exist.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// A TOML file that does not parse or names a key that does not exist.
    #[error("config {origin}: {message}")]
    Parse {
        /// Where the text came from.
        origin: String,
        /// The parser's one-line reason.
        message: String,
    },
    /// A robot's own parameters break a rule.
    #[error("robot {id}: {source}")]
    Robot {
        /// The robot.
        id: crate::model::id::RobotId,
        /// The rule.
        source: Box<Self>,
    },
    /// A number that must be finite and is not.
    #[error("{name} = {} is not a finite number", number(*.value))]
    NotFinite {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A number below its allowed minimum.
    #[error("{name} = {} must be {rule}", number(*.value))]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule, e.g. "greater than 0".
        rule: &'static str,
    },
    /// A control law other than Lee's on a model that has no subswarms to steer by.
    #[error(
        "controller = \"{law}\" steers a flock; model {model} has only Lee's tracking controller"
    )]
    LawNeedsFlock {
        /// The law asked for.
        law: &'static str,
        /// The model.
        model: &'static str,
    },
    /// A `[schedule]` table on a model without behaviours to schedule.
    #[error("[schedule] schedules a flock's constants by behaviour; model {model} has none")]
    ScheduleNeedsFlock {
        /// The model.
        model: &'static str,
    },
    /// A behaviour's scheduled `r_rep` beyond its `r_att`.
    #[error(
        "in {behaviour}, [schedule] gives r_rep = {r_rep} beyond r_att = {r_att}: the repulsion \
         radius must not exceed the attraction radius in any behaviour"
    )]
    ScheduledRadii {
        /// The behaviour.
        behaviour: &'static str,
        /// Its repulsion radius.
        r_rep: f64,
        /// Its attraction radius.
        r_att: f64,
    },
    /// `r_rep > r_att`.
    #[error(
        "r_rep = {r_rep} is greater than r_att = {r_att}: the repulsion radius must not exceed \
         the attraction radius"
    )]
    RepulsionBeyondAttraction {
        /// Repulsion radius.
        r_rep: f64,
        /// Attraction radius.
        r_att: f64,
    },
    /// `T_sampling` not a whole multiple of `T`.
    #[error(
        "sampling_period_s = {} is not a whole multiple (>= 1) of dt_s = {}: \
         sample and hold works on step counts",
        number(*.sampling),
        number(*.dt)
    )]
    SamplingNotMultiple {
        /// The sampling period.
        sampling: f64,
        /// The step.
        dt: f64,
    },
    /// What a run would need in memory is more than it may take; the message gives the figure.
    #[error("{0}")]
    Memory(String),
    /// `steps = 0`.
    #[error("steps = 0: a run needs at least 1 step")]
    ZeroSteps,
    /// More steps than [`MAX_STEPS`].
    #[error("steps = {0}: a run has at most {MAX_STEPS} steps")]
    TooManySteps(String),
    /// A configuration text larger than [`MAX_CONFIG_BYTES`].
    #[error("{origin}: {bytes} bytes is not a configuration (at most {MAX_CONFIG_BYTES} bytes)")]
    TooLarge {
        /// Where the text came from.
        origin: String,
        /// Its size.
        bytes: usize,
    },
    /// A robot count the model cannot take.
    #[error("robots = {count}: {rule}")]
    RobotCount {
        /// The count given.
        count: usize,
        /// The rule it breaks.
        rule: String,
    },
    /// A non-finite initial pose.
    #[error("robot {id} initial pose ({}, {}, {}) is not finite", number(*.x), number(*.y), number(*.theta))]
    PoseNotFinite {
        /// Robot id.
        id: crate::model::id::RobotId,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// Heading.
        theta: f64,
    },
    /// `--tmax` shorter than one step.
    #[error("tmax = {} s is shorter than one step of dt_s = {} s", number(*.tmax), number(*.dt))]
    TmaxTooShort {
        /// The requested time.
        tmax: f64,
        /// The step.
        dt: f64,
    },
}

/// An unknown preset name, with the names that exist.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown preset '{name}' (known: {})", known.join(", "))]
pub struct PresetError {
    /// The name asked for.
    pub name: String,
    /// The presets there are.
    pub known: &'static [&'static str],
}
