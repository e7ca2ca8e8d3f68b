//! The control laws a flocking robot can steer by: what command follows from its subswarms.
//!
//! Each law is its own file with its equations; the step function asks the robot's law through
//! [`ControlLaw`] and knows none of them. `lee` is the dissertation's and the default; `linear`
//! and `additive` are the two alternatives its §5.1 ("Further Research") asks about.

mod additive;
mod lee;
mod linear;

use serde::{Deserialize, Serialize};

use crate::id::RobotId;
use crate::neighbours::Peers;
use crate::params::ModelParams;
use crate::potential::{self, Subswarms};
use crate::rng::Mt19937;
use crate::state::{Behaviour, Command, RobotState};

pub use additive::{Additive, AdditiveMean};
pub use lee::Lee;
pub use linear::{Gains, Linear, LinearSchedule};

/// What a robot knows when it decides, at a sampling step.
#[derive(Clone, Copy, Debug)]
pub struct Situation<'a> {
    /// The robot that decides.
    pub id: RobotId,
    /// Its parameters (gains, radii, limits, sampling period).
    pub params: &'a ModelParams,
    /// The step it decides at (the tick of the run).
    pub step: u64,
    /// Its own state: pose, last command and the velocity its body drove.
    pub me: &'a RobotState,
    /// Its peers as it perceives them, after sensing range, noise, delay and loss, in id order.
    pub peers: &'a Peers<'a>,
    /// The same peers split by the radii `r_rep` and `r_att` (the switched potential's sums).
    pub subswarms: &'a Subswarms,
}

/// What a law decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// Drive this command until the next sampling step.
    Command(Command),
    /// Steer to this point with the tracking controller (eq. 4.5, gains K1 and K2), labelled
    /// `behaviour` for the behaviour state residency time.
    Target {
        /// The behaviour this target stands for.
        behaviour: Behaviour,
        /// The point, metres.
        x: f64,
        /// The point, metres.
        y: f64,
    },
}

impl Decision {
    /// The command it gives a robot in `at`.
    pub fn command(self, at: &Situation<'_>) -> Command {
        match self {
            Self::Command(c) => c,
            Self::Target { behaviour, x, y } => {
                let me = at.me.pose;
                potential::steer(at.params, me, (behaviour, me.x - x, me.y - y))
            }
        }
    }
}

/// How a robot turns its peers into a command: the three built-in laws, and any a user writes
/// (see `examples/boids`).
///
/// A law is called at every sampling step of a flock (between them the robot holds its
/// command) and must be deterministic in its inputs: the multi-process and the in-process run
/// of one seed then give one trajectory, to the bit.
pub trait ControlLaw: Send + Sync {
    /// Its name, as summaries and the monitor show it.
    fn name(&self) -> &str;

    /// The command for a robot in `at`. `rng` is the robot's model stream; the built-in laws
    /// draw from it only in free action, as the original does (four draws), so that they share
    /// their random walks.
    fn decide(&self, at: &Situation<'_>, rng: &mut Mt19937) -> Decision;
}

/// The name of a control law in a configuration (`controller = "…"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// Lee's position tracking controller steering to the subswarm targets (chapter 4).
    #[default]
    Lee,
    /// A linear law in the polar tracking error, with gains scheduled by behaviour.
    Linear,
    /// The additive social potential: the sum of every peer's component (eqs. 4.10, 4.11).
    Additive,
    /// The additive potential on the subswarms' mean components (Lemmas 3 and 5's form):
    /// Lee's law without eq. 4.13's priority, repulsion and attraction superposed.
    AdditiveMean,
}

impl Law {
    /// Every law, in the order they are documented.
    pub const ALL: [Self; 4] = [Self::Lee, Self::Linear, Self::Additive, Self::AdditiveMean];

    /// The law itself.
    pub fn get(self) -> &'static dyn ControlLaw {
        match self {
            Self::Lee => &Lee,
            Self::Linear => &Linear,
            Self::Additive => &Additive,
            Self::AdditiveMean => &AdditiveMean,
        }
    }

    /// Its configuration name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lee => "lee",
            Self::Linear => "linear",
            Self::Additive => "additive",
            Self::AdditiveMean => "additive-mean",
        }
    }

    /// Whether this is the default law (serde's `skip_serializing_if`, which passes a reference).
    #[allow(clippy::trivially_copy_pass_by_ref)]
    pub fn is_default(&self) -> bool {
        *self == Self::Lee
    }
}
