//! The configuration's numeric keys by name: the one table that a sweep's `--param` and a
//! study's axis set a value through, so that no key is accepted without a place to put it
//! (a key missing from a separate match once set `sampling_period_s` instead).

use super::Config;
use crate::model::gains::Gain;
use crate::model::schedule::{self, BEHAVIOURS};
use crate::model::state::Behaviour;

/// A numeric key: one of the six constants, one behaviour's scheduled constant, or another
/// number of the swarm's or its `[sensing]` table's.
#[derive(Clone, Copy, Debug)]
pub enum NumericKey {
    /// A top-level constant, `k1` … `r_att`.
    Gain(Gain),
    /// `schedule.BEHAVIOUR.KEY` (every constant but `k_random`, which no behaviour has).
    Scheduled(Behaviour, Gain),
    /// Any other number, with its unit and where it goes.
    Other(&'static str, &'static str, fn(&mut Config, f64)),
}

/// The numbers that are neither constants nor scheduled, in the order `--help` lists them.
const OTHERS: [NumericKey; 16] = [
    NumericKey::Other("r_desired", "m", |c, v| c.r_desired = v),
    NumericKey::Other("epsilon", "m", |c, v| c.epsilon = v),
    NumericKey::Other("sampling_period_s", "s", |c, v| c.sampling_period_s = v),
    NumericKey::Other("v_max", "m/s", |c, v| c.v_max = v),
    NumericKey::Other("omega_max", "rad/s", |c, v| c.omega_max = v),
    NumericKey::Other("robot_radius_m", "m", |c, v| c.robot_radius_m = v),
    NumericKey::Other("wheel_base_m", "m", |c, v| c.wheel_base_m = v),
    NumericKey::Other("wheel_speed_max", "m/s", |c, v| c.wheel_speed_max = v),
    NumericKey::Other("tau_s", "s", |c, v| c.tau_s = v),
    NumericKey::Other("a_max", "m/s²", |c, v| c.a_max = v),
    NumericKey::Other("alpha_max", "rad/s²", |c, v| c.alpha_max = v),
    // The `[sensing]` table's keys.
    NumericKey::Other("range_m", "m", |c, v| c.sensing.range_m = v),
    NumericKey::Other("noise_sd_m", "m", |c, v| c.sensing.noise_sd_m = v),
    // A whole number of 0 or more: whoever takes the value from a user checks that.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    NumericKey::Other("delay_steps", "steps", |c, v| {
        c.sensing.delay_steps = v as u64;
    }),
    NumericKey::Other("loss", "share of readings", |c, v| c.sensing.loss = v),
    NumericKey::Other("loss_burst_steps", "steps", |c, v| {
        c.sensing.loss_burst_steps = v;
    }),
];

impl NumericKey {
    /// Every numeric key: the constants, the other numbers, then each behaviour's constants.
    pub fn all() -> impl Iterator<Item = Self> {
        Gain::ALL
            .into_iter()
            .map(Self::Gain)
            .chain(OTHERS)
            .chain(BEHAVIOURS.into_iter().flat_map(|b| {
                Gain::ALL
                    .into_iter()
                    .filter(|&g| g != Gain::KRandom)
                    .map(move |g| Self::Scheduled(b, g))
            }))
    }

    /// The key called `name`, if there is one.
    pub fn named(name: &str) -> Option<Self> {
        Self::all().find(|k| k.name() == name)
    }

    /// Its name in a configuration (a table's keys with the table's name before them).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gain(g) => g.key(),
            Self::Scheduled(b, g) => schedule::key(b, g),
            Self::Other(name, _, _) => name,
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Gain(g) | Self::Scheduled(_, g) => g.unit(),
            Self::Other(_, unit, _) => unit,
        }
    }

    /// Sets it to `value` in `cfg`.
    pub fn set(self, cfg: &mut Config, value: f64) {
        match self {
            Self::Gain(g) => *g.in_mut(&mut cfg.gains) = value,
            Self::Scheduled(b, g) => {
                let entry = cfg.schedule.of_mut(b).get_or_insert_with(Default::default);
                *g.given_mut(entry) = Some(value);
            }
            Self::Other(_, _, set) => set(cfg, value),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_23_every_numeric_key_is_named_once_with_its_unit() {
        let keys: Vec<NumericKey> = NumericKey::all().collect();
        // Six constants, sixteen other numbers, five constants in each of three behaviours.
        assert_eq!(keys.len(), 6 + 16 + 15);
        let mut names: Vec<&str> = keys.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), keys.len(), "a name given twice");
        for k in keys {
            assert!(!k.unit().is_empty(), "{}", k.name());
            assert_eq!(
                NumericKey::named(k.name()).map(NumericKey::name),
                Some(k.name())
            );
        }
        assert!(NumericKey::named("schedule.free.k_random").is_none());
        assert!(NumericKey::named("k4").is_none());
    }
}
