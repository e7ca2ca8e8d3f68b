//! The closed sets the per-robot step branches on: which model a robot runs, how it takes a
//! subswarm's centre and which control law it steers by. The configuration names them; the model owns them, so that it needs
//! nothing from the run above it.

use serde::{Deserialize, Serialize};

/// Which of the dissertation's models a run simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Article 3 (chapter 4, code C.1): the switched social potential of an M-robot swarm.
    Flock,
    /// Article 1 (chapter 2, code A.1): two robots keeping a desired separation `r_d ± ε`.
    Pair,
    /// Article 2 (chapter 3, code B.1): the quadratic attractive function, ideal versus tracked.
    ApfAttract,
    /// Article 2 (chapter 3, code B.2): the `f3` repulsive function, ideal versus tracked.
    ApfRepulse,
}

impl Model {
    /// The name used in configs, JSON and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Self::Flock => "flock",
            Self::Pair => "pair",
            Self::ApfAttract => "apf-attract",
            Self::ApfRepulse => "apf-repulse",
        }
    }

    /// Whether robots of this model see each other (the APF models run independent robots).
    pub fn is_interacting(self) -> bool {
        matches!(self, Self::Flock | Self::Pair)
    }
}

/// How the centre of a repulsion or attraction subswarm is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CenterMode {
    /// As code C.1 computes it: the sums start at the robot's own position and are divided by
    /// the number of peers. Only this reproduces the published Table 4.1.
    Dissertation,
    /// As equations 4.18 and 4.23 write it: the mean of the peers in the subswarm.
    Peers,
}

impl CenterMode {
    /// The name used in configs, JSON and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Self::Dissertation => "dissertation",
            Self::Peers => "peers",
        }
    }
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
