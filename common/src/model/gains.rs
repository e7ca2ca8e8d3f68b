//! The switched potential's six constants, written once: the tracking controller's gains K1
//! and K2, the repulsion gain K3, free action's step `K_random` and the two radii. The
//! configuration, a robot's own overrides, a behaviour's schedule, the model's parameters, the
//! metrics and the sweep all hold them as [`Gains`] (every one) or [`Scheduled`] (some), and
//! name them through [`Gain`].

use serde::{Deserialize, Serialize};

/// The six constants, each in its unit. In a configuration file they are top-level keys.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// Tracking controller gain `K1` (distance), 1/s.
    pub k1: f64,
    /// Tracking controller gain `K2` (heading), 1/s.
    pub k2: f64,
    /// Repulsion gain `K3`, 1/s: `K3/K1` scales the step away from the repulsion centre
    /// (flock, apf-repulse).
    pub k3: f64,
    /// Largest free-action step per axis `K_random`, metres (flock, pair).
    pub k_random: f64,
    /// Repulsion radius `r_rep`, metres (flock, apf-repulse).
    pub r_rep: f64,
    /// Attraction radius `r_att`, metres (flock).
    pub r_att: f64,
}

/// One of the six, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Gain {
    /// `K1`.
    K1,
    /// `K2`.
    K2,
    /// `K3`.
    K3,
    /// `K_random`.
    KRandom,
    /// `r_rep`.
    RRep,
    /// `r_att`.
    RAtt,
}

impl Gain {
    /// The six, in the order a configuration writes them.
    pub const ALL: [Self; 6] = [
        Self::K1,
        Self::K2,
        Self::K3,
        Self::KRandom,
        Self::RRep,
        Self::RAtt,
    ];

    /// Its key in a configuration.
    pub fn key(self) -> &'static str {
        match self {
            Self::K1 => "k1",
            Self::K2 => "k2",
            Self::K3 => "k3",
            Self::KRandom => "k_random",
            Self::RRep => "r_rep",
            Self::RAtt => "r_att",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::K1 | Self::K2 | Self::K3 => "1/s",
            Self::KRandom | Self::RRep | Self::RAtt => "m",
        }
    }

    /// Whether it must be greater than 0 (K1 and the radii), not only at least 0.
    pub fn is_positive(self) -> bool {
        matches!(self, Self::K1 | Self::RRep | Self::RAtt)
    }

    /// Its value in `g`.
    pub fn of(self, g: &Gains) -> f64 {
        let mut g = *g;
        *self.in_mut(&mut g)
    }

    /// Its place in `g`.
    pub fn in_mut(self, g: &mut Gains) -> &mut f64 {
        match self {
            Self::K1 => &mut g.k1,
            Self::K2 => &mut g.k2,
            Self::K3 => &mut g.k3,
            Self::KRandom => &mut g.k_random,
            Self::RRep => &mut g.r_rep,
            Self::RAtt => &mut g.r_att,
        }
    }

    /// Its place in `s`.
    pub fn given_mut(self, s: &mut Scheduled) -> &mut Option<f64> {
        match self {
            Self::K1 => &mut s.k1,
            Self::K2 => &mut s.k2,
            Self::K3 => &mut s.k3,
            Self::KRandom => &mut s.k_random,
            Self::RRep => &mut s.r_rep,
            Self::RAtt => &mut s.r_att,
        }
    }

    /// Its value in `s`, if given.
    pub fn given(self, s: &Scheduled) -> Option<f64> {
        let mut s = *s;
        *self.given_mut(&mut s)
    }
}

impl Gains {
    /// These with `s`'s in place of their own, where `s` gives them.
    #[must_use]
    pub fn with(mut self, s: &Scheduled) -> Self {
        for g in Gain::ALL {
            if let Some(v) = g.given(s) {
                *g.in_mut(&mut self) = v;
            }
        }
        self
    }
}

/// Some of the six, each optional (absent: the robot's own): one behaviour's in a schedule,
/// and one robot's own in a `[[robots]]` entry. A schedule gives no `k_random`: free action's
/// step is a robot's own, never a behaviour's (the configuration refuses it there).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheduled {
    /// `K1`, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// `K2`, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// `K3`, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k3: Option<f64>,
    /// `K_random`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_random: Option<f64>,
    /// `r_rep`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_rep: Option<f64>,
    /// `r_att`, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_att: Option<f64>,
}

impl Scheduled {
    /// Each constant given, with what it is.
    pub fn given(&self) -> impl Iterator<Item = (Gain, f64)> + '_ {
        Gain::ALL
            .into_iter()
            .filter_map(|g| g.given(self).map(|v| (g, v)))
    }

    /// Whether it gives none.
    pub fn is_empty(&self) -> bool {
        self.given().next().is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> Gains {
        crate::run::preset::by_name("flock-2d").unwrap().gains
    }

    #[test]
    fn each_gain_names_its_own_field() {
        let mut g = gains();
        let mut s = Scheduled::default();
        for (i, gain) in Gain::ALL.into_iter().enumerate() {
            *gain.in_mut(&mut g) = i as f64;
            *gain.given_mut(&mut s) = Some(i as f64 + 0.5);
        }
        let written = toml::to_string(&g).unwrap();
        for (i, gain) in Gain::ALL.into_iter().enumerate() {
            assert_eq!(gain.of(&g), i as f64);
            assert_eq!(gain.given(&s), Some(i as f64 + 0.5));
            assert!(
                written.contains(&format!("{} = {i}", gain.key())),
                "{written}"
            );
        }
        assert_eq!(s.given().count(), 6);
    }

    #[test]
    fn an_override_replaces_only_what_it_gives() {
        let s = Scheduled {
            k3: Some(4.0),
            r_rep: Some(16.0),
            ..Scheduled::default()
        };
        let g = gains().with(&s);
        assert_eq!((g.k3, g.r_rep), (4.0, 16.0));
        assert_eq!(
            Gains {
                k3: 2.0,
                r_rep: 15.0,
                ..g
            },
            gains()
        );
        assert_eq!(gains().with(&Scheduled::default()), gains());
        assert!(Scheduled::default().is_empty() && !s.is_empty());
    }
}
