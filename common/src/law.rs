//! The control laws a flocking robot can steer by: what command follows from its subswarms.
//!
//! Each law is its own file with its equations; the step function asks the robot's law through
//! [`ControlLaw`] and knows none of them. `lee` is the dissertation's and the default; `linear`
//! and `additive` are the two alternatives its §5.1 ("Further Research") asks about.

mod additive;
mod lee;
mod linear;

use serde::{Deserialize, Serialize};

use crate::params::ModelParams;
use crate::potential::Subswarms;
use crate::rng::Mt19937;
use crate::state::{Command, Pose};

pub use additive::Additive;
pub use lee::Lee;
pub use linear::{Gains, Linear, LinearSchedule};

/// How a robot turns its peers into a command.
pub trait ControlLaw: Sync {
    /// The command at a sampling step for a robot at `me`, its peers classified in `s`. `rng`
    /// is the robot's model stream; a law draws from it only in free action, as the original
    /// does (four draws), so that the laws share their random walks.
    fn decide(&self, p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937) -> Command;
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
}

impl Law {
    /// Every law, in the order they are documented.
    pub const ALL: [Self; 3] = [Self::Lee, Self::Linear, Self::Additive];

    /// The law itself.
    pub fn get(self) -> &'static dyn ControlLaw {
        match self {
            Self::Lee => &Lee,
            Self::Linear => &Linear,
            Self::Additive => &Additive,
        }
    }

    /// Its configuration name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lee => "lee",
            Self::Linear => "linear",
            Self::Additive => "additive",
        }
    }

    /// Whether this is the default law (serde's `skip_serializing_if`, which passes a reference).
    #[allow(clippy::trivially_copy_pass_by_ref)]
    pub fn is_default(&self) -> bool {
        *self == Self::Lee
    }
}
