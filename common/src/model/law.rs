//! The control laws a flocking robot can steer by: what command follows from its subswarms.
//!
//! Each law is its own file with its equations; the step function asks the robot's law through
//! [`ControlLaw`] and knows none of them. `lee` is the dissertation's and the default; `linear`
//! and `additive` are the two alternatives its §5.1 ("Further Research") asks about.

mod additive;
mod lee;
mod linear;

use crate::model::id::RobotId;
use crate::model::neighbours::Peers;
use crate::model::params::ModelParams;
use crate::model::potential::{self, Subswarms};
use crate::model::rng::Mt19937;
use crate::model::state::{Behaviour, Command, RobotState};

pub use additive::{Additive, AdditiveMean};
pub use lee::Lee;
pub use linear::Linear;
// Where a law is named, it is also run: the name is the model's, the law is here.
pub use crate::model::mode::Law;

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

impl Law {
    /// The law itself.
    pub fn get(self) -> &'static dyn ControlLaw {
        match self {
            Self::Lee => &Lee,
            Self::Linear => &Linear,
            Self::Additive => &Additive,
            Self::AdditiveMean => &AdditiveMean,
        }
    }
}
