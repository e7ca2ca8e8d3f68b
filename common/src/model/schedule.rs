//! Gains by behaviour: the `[schedule]` table of the switched potential's constants and the
//! `[linear]` table of the linear law's.
//!
//! Gain scheduling by behaviour (§5.1's "gain scheduling of the controller constants", carried
//! from the linear law's (`k_ρ`, `k_α`) to the switched potential's own constants): a robot in one
//! behaviour steers and classifies its peers with that behaviour's K1, K2, K3, `r_rep` and
//! `r_att`, where the `[schedule]` table gives them.
//!
//! The behaviour a robot is in is the one it decided at its last sampling step (a robot starts
//! in free action). Scheduling the radii gives the switching hysteresis: with a larger `r_rep`
//! in repulsion, a robot that entered repulsion inside `r_rep` leaves it only beyond the larger
//! radius; with a smaller `r_att` in attraction, attraction holds until the peers come within
//! the smaller one.

use serde::{Deserialize, Serialize};

use crate::model::gains::{Gain, Scheduled};
use crate::model::state::Behaviour;

/// The `[schedule]` table: constants per behaviour, each optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// In repulsion.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "behaviours_entry"
    )]
    pub repulsion: Option<Scheduled>,
    /// In attraction.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "behaviours_entry"
    )]
    pub attraction: Option<Scheduled>,
    /// In free action.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "behaviours_entry"
    )]
    pub free: Option<Scheduled>,
}

/// One behaviour's entry, as a robot's keys but `k_random`: free action's step is a robot's
/// own, never a behaviour's, and the entry refuses it as the key it is.
fn behaviours_entry<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Scheduled>, D::Error> {
    const KEYS: &[&str] = &["k1", "k2", "k3", "r_rep", "r_att"];
    let entry = Option::<Scheduled>::deserialize(d)?;
    if entry.is_some_and(|e| e.k_random.is_some()) {
        return Err(serde::de::Error::unknown_field(Gain::KRandom.key(), KEYS));
    }
    Ok(entry)
}

/// The behaviours a flock's schedule has an entry for, as the table names them.
pub const BEHAVIOURS: [Behaviour; 3] =
    [Behaviour::Repulsion, Behaviour::Attraction, Behaviour::Free];

impl Schedule {
    /// Whether no behaviour has constants of its own.
    pub fn is_empty(&self) -> bool {
        [self.repulsion, self.attraction, self.free]
            .iter()
            .all(|s| s.is_none_or(|s| s == Scheduled::default()))
    }

    /// The entry of `behaviour` (free action's for any other than repulsion and attraction).
    pub fn of(&self, behaviour: Behaviour) -> Option<Scheduled> {
        match behaviour {
            Behaviour::Repulsion => self.repulsion,
            Behaviour::Attraction => self.attraction,
            Behaviour::Convergence | Behaviour::Free => self.free,
        }
    }

    /// The entry of `behaviour`, to write.
    pub fn of_mut(&mut self, behaviour: Behaviour) -> &mut Option<Scheduled> {
        match behaviour {
            Behaviour::Repulsion => &mut self.repulsion,
            Behaviour::Attraction => &mut self.attraction,
            Behaviour::Convergence | Behaviour::Free => &mut self.free,
        }
    }

    /// Every constant given, with its key (`schedule.BEHAVIOUR.KEY`) and what it is, for
    /// validation.
    pub fn given(&self) -> impl Iterator<Item = (&'static str, Gain, f64)> + '_ {
        BEHAVIOURS
            .into_iter()
            .filter_map(|b| self.of(b).map(|s| (b, s)))
            .flat_map(|(b, s)| {
                Gain::ALL
                    .into_iter()
                    .filter_map(move |g| g.given(&s).map(|v| (key(b, g), g, v)))
            })
    }
}

/// The key of `gain` in `behaviour`'s entry, `schedule.BEHAVIOUR.KEY`: made once, kept for the
/// process's life so that an error can name it as it names every other key.
pub fn key(behaviour: Behaviour, gain: Gain) -> &'static str {
    static KEYS: std::sync::OnceLock<Vec<(Behaviour, Gain, &'static str)>> =
        std::sync::OnceLock::new();
    let keys = KEYS.get_or_init(|| {
        BEHAVIOURS
            .into_iter()
            .flat_map(|b| Gain::ALL.into_iter().map(move |g| (b, g)))
            .map(|(b, g)| {
                let name: &'static str =
                    Box::leak(format!("schedule.{}.{}", table_name(b), g.key()).into_boxed_str());
                (b, g, name)
            })
            .collect()
    });
    let table = match behaviour {
        Behaviour::Convergence => Behaviour::Free,
        b => b,
    };
    keys.iter()
        .find(|(b, g, _)| *b == table && *g == gain)
        .map(|(_, _, k)| *k)
        .expect("every behaviour's table and every gain have a key")
}

/// The name of `behaviour`'s entry in the `[schedule]` table.
pub fn table_name(behaviour: Behaviour) -> &'static str {
    match behaviour {
        Behaviour::Repulsion => "repulsion",
        Behaviour::Attraction => "attraction",
        Behaviour::Convergence | Behaviour::Free => "free",
    }
}

/// The linear law's gains in one behaviour.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearGains {
    /// Distance gain `k_ρ`, 1/s.
    pub k_rho: f64,
    /// Bearing gain `k_α`, 1/s.
    pub k_alpha: f64,
}

/// The `[linear]` table: gains per behaviour, each optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearSchedule {
    /// In repulsion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repulsion: Option<LinearGains>,
    /// In attraction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction: Option<LinearGains>,
    /// In free action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free: Option<LinearGains>,
}

impl LinearSchedule {
    /// Whether no behaviour has gains of its own.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// The gains of `behaviour`, `(k1, k2)` where the table has none.
    pub fn gains(&self, behaviour: Behaviour, k1: f64, k2: f64) -> LinearGains {
        let own = match behaviour {
            Behaviour::Repulsion => self.repulsion,
            Behaviour::Attraction => self.attraction,
            _ => self.free,
        };
        own.unwrap_or(LinearGains {
            k_rho: k1,
            k_alpha: k2,
        })
    }

    /// Every gain given, with its name, for validation.
    pub fn given(&self) -> impl Iterator<Item = (&'static str, f64)> {
        [
            (
                self.repulsion,
                ["linear.repulsion.k_rho", "linear.repulsion.k_alpha"],
            ),
            (
                self.attraction,
                ["linear.attraction.k_rho", "linear.attraction.k_alpha"],
            ),
            (self.free, ["linear.free.k_rho", "linear.free.k_alpha"]),
        ]
        .into_iter()
        .filter_map(|(g, [rho, alpha])| g.map(|g| [(rho, g.k_rho), (alpha, g.k_alpha)]))
        .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::ModelParams;

    #[test]
    fn a_behaviour_takes_its_own_constants_and_the_robots_where_it_has_none() {
        let p = ModelParams::from(&crate::run::preset::by_name("flock-2d").unwrap());
        let s = Schedule {
            repulsion: Some(Scheduled {
                r_rep: Some(16.0),
                k3: Some(4.0),
                ..Scheduled::default()
            }),
            free: Some(Scheduled::default()),
            ..Schedule::default()
        };
        assert!(!s.is_empty());
        assert!(Schedule::default().is_empty());
        assert!(
            Schedule {
                free: Some(Scheduled::default()),
                ..Schedule::default()
            }
            .is_empty()
        );
        let q = p.scheduled(&s, Behaviour::Repulsion);
        assert_eq!(
            (q.gains.r_rep, q.gains.k3, q.gains.r_att, q.gains.k1),
            (16.0, 4.0, p.gains.r_att, p.gains.k1)
        );
        assert_eq!(p.scheduled(&s, Behaviour::Attraction), p);
        assert_eq!(p.scheduled(&s, Behaviour::Free), p);
    }

    #[test]
    fn each_behaviour_and_gain_has_its_key() {
        assert_eq!(key(Behaviour::Repulsion, Gain::K1), "schedule.repulsion.k1");
        assert_eq!(
            key(Behaviour::Convergence, Gain::RAtt),
            "schedule.free.r_att"
        );
        let s = Schedule {
            attraction: Some(Scheduled {
                k2: Some(3.0),
                ..Scheduled::default()
            }),
            ..Schedule::default()
        };
        assert_eq!(
            s.given().collect::<Vec<_>>(),
            [("schedule.attraction.k2", Gain::K2, 3.0)]
        );
    }
}
