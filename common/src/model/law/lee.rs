//! Lee's position tracking controller (eq. 4.5) steering to the targets of the switched social
//! potential (eqs. 4.12–4.15): the dissertation's law, bit for bit the original code's.

use super::{ControlLaw, Decision, Situation};
use crate::model::potential;
use crate::model::rng::Mt19937;

/// The dissertation's law.
#[derive(Clone, Copy, Debug)]
pub struct Lee;

impl ControlLaw for Lee {
    fn name(&self) -> &'static str {
        "lee"
    }

    fn decide(&self, at: &Situation<'_>, rng: &mut Mt19937) -> Decision {
        Decision::Command(potential::decide(at.params, at.me.pose, at.subswarms, rng))
    }
}
