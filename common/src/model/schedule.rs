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

use crate::model::state::Behaviour;

/// Gains and radii that replace some of a robot's, each optional (absent: the robot's own):
/// one behaviour's in a schedule, and one robot's own in a `[[robots]]` entry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheduled {
    /// `K1`, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// `K2`, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// `K3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k3: Option<f64>,
    /// `K_random`, metres (a robot's own only: a schedule leaves free action's step alone).
    #[serde(skip)]
    pub k_random: Option<f64>,
    /// `r_rep`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_rep: Option<f64>,
    /// `r_att`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_att: Option<f64>,
}

/// The `[schedule]` table: constants per behaviour, each optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// In repulsion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repulsion: Option<Scheduled>,
    /// In attraction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction: Option<Scheduled>,
    /// In free action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free: Option<Scheduled>,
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

    /// Every constant given, with its key and whether it must be greater than 0 (K1, the
    /// radii) or only not below it (K2, K3), for validation.
    pub fn given(&self) -> impl Iterator<Item = (&'static str, f64, bool)> {
        const KEYS: [[&str; 5]; 3] = [
            [
                "schedule.repulsion.k1",
                "schedule.repulsion.k2",
                "schedule.repulsion.k3",
                "schedule.repulsion.r_rep",
                "schedule.repulsion.r_att",
            ],
            [
                "schedule.attraction.k1",
                "schedule.attraction.k2",
                "schedule.attraction.k3",
                "schedule.attraction.r_rep",
                "schedule.attraction.r_att",
            ],
            [
                "schedule.free.k1",
                "schedule.free.k2",
                "schedule.free.k3",
                "schedule.free.r_rep",
                "schedule.free.r_att",
            ],
        ];
        [self.repulsion, self.attraction, self.free]
            .into_iter()
            .zip(KEYS)
            .filter_map(|(s, keys)| s.map(|s| (s, keys)))
            .flat_map(|(s, keys)| {
                let values = [s.k1, s.k2, s.k3, s.r_rep, s.r_att];
                let positive = [true, false, false, true, true];
                keys.into_iter()
                    .zip(values)
                    .zip(positive)
                    .filter_map(|((k, v), p)| v.map(|v| (k, v, p)))
            })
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
        assert_eq!((q.r_rep, q.k3, q.r_att, q.k1), (16.0, 4.0, p.r_att, p.k1));
        assert_eq!(p.scheduled(&s, Behaviour::Attraction), p);
        assert_eq!(p.scheduled(&s, Behaviour::Free), p);
    }
}
