//! Lee's position tracking controller (eq. 4.5) steering to the targets of the switched social
//! potential (eqs. 4.12–4.15): the dissertation's law, bit for bit the original code's.

use super::ControlLaw;
use crate::params::ModelParams;
use crate::potential::{self, Subswarms};
use crate::rng::Mt19937;
use crate::state::{Command, Pose};

/// The dissertation's law.
#[derive(Clone, Copy, Debug)]
pub struct Lee;

impl ControlLaw for Lee {
    fn decide(&self, p: &ModelParams, me: Pose, s: &Subswarms, rng: &mut Mt19937) -> Command {
        potential::decide(p, me, s, rng)
    }
}
