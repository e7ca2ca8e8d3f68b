//! What a robot is at one step: its pose, the behaviour it is in and the command it holds.

use serde::{Deserialize, Serialize};

use crate::model::controller::Velocity;
use crate::model::geometry::Position;

/// A planar pose in the inertial frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians; never wrapped (the original code lets it accumulate).
    pub theta: f64,
}

impl Pose {
    /// A pose at `position` heading `theta` radians.
    pub fn at(position: Position, theta: f64) -> Self {
        Self {
            x: position.x,
            y: position.y,
            theta,
        }
    }

    /// Where the robot is.
    pub fn position(&self) -> Position {
        Position::new(self.x, self.y)
    }

    /// Whether every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// A behavioural state (basis behaviour) of the dissertation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[repr(u8)]
pub enum Behaviour {
    /// Flock: a peer is within `r_rep` (Article 3 state 1). APF: inside the repulsion radius.
    Repulsion = 0,
    /// Flock: a peer is at or beyond `r_att` (Article 3 state 2). APF: attracted to the goal.
    Attraction = 1,
    /// Free action: random wandering, or standing still in the APF models.
    Free = 2,
    /// Pair: converging to the desired separation (Article 1 state 1).
    Convergence = 3,
}

impl Behaviour {
    /// All behaviours, in index order.
    pub const ALL: [Self; 4] = [
        Self::Repulsion,
        Self::Attraction,
        Self::Free,
        Self::Convergence,
    ];

    /// Dense index, for counters.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The inverse of [`Behaviour::index`].
    pub fn from_index(i: u8) -> Option<Self> {
        Self::ALL.get(usize::from(i)).copied()
    }

    /// Lower-case name used in JSON and on screen.
    pub fn name(self) -> &'static str {
        match self {
            Self::Repulsion => "repulsion",
            Self::Attraction => "attraction",
            Self::Free => "free",
            Self::Convergence => "convergence",
        }
    }

    /// The state number the original code stores: C.1 uses 1 repulsion, 2 attraction, 3 free;
    /// A.1 (and B.1) use 1 convergence/attraction, 2 free.
    pub fn dissertation_code(self, two_state: bool) -> u8 {
        match (self, two_state) {
            (Self::Free, false) => 3,
            (Self::Attraction, false) | (Self::Free, true) => 2,
            _ => 1,
        }
    }
}

/// The command a robot holds between two samples of its sample-and-hold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// The behaviour that produced the command.
    pub behaviour: Behaviour,
    /// Linear velocity, m/s.
    pub v: f64,
    /// Angular velocity, rad/s.
    pub omega: f64,
}

impl Command {
    /// The original's initial row: state "free" with `v = ω = 0`, a placeholder that the BSRT
    /// count includes (docs/ORIGINAL.md §2).
    pub const PLACEHOLDER: Self = Self {
        behaviour: Behaviour::Free,
        v: 0.0,
        omega: 0.0,
    };
}

/// One robot at one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// Where it is.
    pub pose: Pose,
    /// The command that brought it here (the placeholder at step 0).
    pub command: Command,
    /// The velocity it drove to get here: the command through the body's limits and response
    /// (`crate::model::drive`); at rest at step 0.
    pub driven: Velocity,
}

impl RobotState {
    /// A robot at rest at `pose`, holding the placeholder command.
    pub fn at(pose: Pose) -> Self {
        Self {
            pose,
            command: Command::PLACEHOLDER,
            driven: Velocity { v: 0.0, omega: 0.0 },
        }
    }
}
