//! The dissertation's simulations as named presets (Tables 2.1 and 4.1, codes A.1, B.1, B.2, C.1).

use crate::model::gains::Gains;
use crate::run::config::{
    CenterMode, Config, InitialPose, Model, PresetError, RngMode, dissertation_star,
};

/// Every preset name, in the order `--help` and the README list them.
pub const NAMES: [&str; 14] = [
    "demo",
    "flock-1a",
    "flock-1b",
    "flock-2a",
    "flock-2b",
    "flock-2c",
    "flock-2d",
    "pair-1a",
    "pair-1b",
    "pair-1c",
    "pair-1d",
    "pair-1e",
    "apf-attract",
    "apf-repulse",
];

/// The preset used when none is named: the live demo.
pub const DEFAULT: &str = "demo";

/// Neighbour spacing of the dissertation's four-robot start, `√200` metres.
pub const DISSERTATION_SPACING_M: f64 = 14.142_135_623_730_951;

/// The configuration of a named preset.
pub fn by_name(name: &str) -> Result<Config, PresetError> {
    let cfg = match name {
        "demo" => Config {
            preset: "demo".into(),
            ..flock(25.0, 15.0)
        },
        "flock-1b" => Config {
            preset: name.into(),
            robots: poses(&[(9.0, 1.0), (10.0, 0.0), (9.0, -1.0), (-10.0, 0.0)]),
            ..flock(25.0, 15.0)
        },
        "flock-2a" => Config {
            preset: name.into(),
            ..flock(23.0, 17.0)
        },
        "flock-2b" => Config {
            preset: name.into(),
            ..flock(23.5, 16.5)
        },
        "flock-2c" => Config {
            preset: name.into(),
            ..flock(23.75, 16.25)
        },
        "flock-1a" | "flock-2d" => Config {
            preset: name.into(),
            ..flock(25.0, 15.0)
        },
        "pair-1a" => Config {
            preset: name.into(),
            ..pair(1.0)
        },
        "pair-1b" => Config {
            preset: name.into(),
            ..pair(2.0)
        },
        "pair-1c" => Config {
            preset: name.into(),
            ..pair(3.0)
        },
        "pair-1d" => Config {
            preset: name.into(),
            ..pair(4.0)
        },
        "pair-1e" => Config {
            preset: name.into(),
            ..pair(5.0)
        },
        "apf-attract" => Config {
            preset: name.into(),
            model: Model::ApfAttract,
            steps: 5_000,
            dt_s: 0.001,
            sampling_period_s: 0.001,
            gains: Gains {
                k1: 1.0,
                k2: 5.0,
                ..FLOCK_GAINS
            },
            epsilon: 1.0,
            robots: dissertation_star(1000.0),
            ..flock(25.0, 15.0)
        },
        "apf-repulse" => Config {
            preset: name.into(),
            model: Model::ApfRepulse,
            steps: 10_000,
            gains: Gains {
                r_rep: 5.0,
                r_att: 25.0,
                ..FLOCK_GAINS
            },
            robots: dissertation_star(1.0),
            ..flock(25.0, 15.0)
        },
        other => {
            return Err(PresetError {
                name: other.to_owned(),
                known: &NAMES,
            });
        }
    };
    Ok(cfg)
}

/// What a preset is, for `--help` and the README.
pub fn describe(name: &str) -> &'static str {
    match name {
        "demo" => "live demo: 4 robots, r_att 25, r_rep 15 (the default)",
        "flock-1a" => "Article 3 simulation 1a: 4 robots N/E/S/W at 10 m, r_att 25, r_rep 15",
        "flock-1b" => {
            "Article 3 simulation 1b: start (9,1) (10,0) (9,-1) (-10,0), r_att 25, r_rep 15"
        }
        "flock-2a" => "Table 4.1 simulation 2a: r_att 23, r_rep 17",
        "flock-2b" => "Table 4.1 simulation 2b: r_att 23.5, r_rep 16.5",
        "flock-2c" => "Table 4.1 simulation 2c: r_att 23.75, r_rep 16.25",
        "flock-2d" => "Table 4.1 simulation 2d: r_att 25, r_rep 15",
        "pair-1a" => "Table 2.1 simulation 1a: two robots, r_d 50, epsilon 1",
        "pair-1b" => "Table 2.1 simulation 1b: epsilon 2",
        "pair-1c" => "Table 2.1 simulation 1c: epsilon 3",
        "pair-1d" => "Table 2.1 simulation 1d: epsilon 4",
        "pair-1e" => "Table 2.1 simulation 1e: epsilon 5",
        "apf-attract" => "Article 2 code B.1: quadratic attraction, 8 starts at 1000 m",
        "apf-repulse" => "Article 2 code B.2: f3 repulsion, r_rep 5, 8 starts at 1 m",
        _ => "",
    }
}

/// Article 3's constants (chapter 4): `K1 = 2, K2 = 10, K3 = 2, K_random = 10`, with Table 4.1
/// simulation 2d's radii.
const FLOCK_GAINS: Gains = Gains {
    k1: 2.0,
    k2: 10.0,
    k3: 2.0,
    k_random: 10.0,
    r_rep: 15.0,
    r_att: 25.0,
};

fn flock(r_att: f64, r_rep: f64) -> Config {
    Config {
        preset: "custom".into(),
        model: Model::Flock,
        seed: 1,
        steps: 6_000,
        dt_s: 0.01,
        sampling_period_s: 0.01,
        rng: RngMode::PerRobot,
        center: CenterMode::Dissertation,
        gains: Gains {
            r_rep,
            r_att,
            ..FLOCK_GAINS
        },
        r_desired: 50.0,
        epsilon: 1.0,
        v_max: 0.0,
        omega_max: 0.0,
        wheel_base_m: 0.0,
        wheel_speed_max: 0.0,
        tau_s: 0.0,
        a_max: 0.0,
        alpha_max: 0.0,
        robot_radius_m: crate::run::config::DEFAULT_ROBOT_RADIUS_M,
        controller: crate::model::law::Law::Lee,
        linear: crate::model::schedule::LinearSchedule::default(),
        schedule: crate::model::schedule::Schedule::default(),
        sensing: crate::model::sensing::Sensing::default(),
        robots: poses(&[(0.0, 10.0), (10.0, 0.0), (0.0, -10.0), (-10.0, 0.0)]),
    }
}

fn pair(epsilon: f64) -> Config {
    Config {
        model: Model::Pair,
        gains: Gains {
            k1: 20.0,
            k2: 20.0,
            k3: 0.0,
            // Table 2.1's text says 10; the listing's 5 does not reproduce Table 2.2 (docs/ORIGINAL.md §3).
            k_random: 10.0,
            ..FLOCK_GAINS
        },
        r_desired: 50.0,
        epsilon,
        robots: poses(&[(20.0, 0.0), (0.0, 20.0)]),
        ..flock(25.0, 15.0)
    }
}

fn poses(xy: &[(f64, f64)]) -> Vec<InitialPose> {
    xy.iter()
        .map(|&(x, y)| InitialPose::at(x, y, 0.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_preset_exists_and_is_valid() {
        for name in NAMES {
            let cfg = by_name(name).unwrap();
            cfg.validate().unwrap();
            assert!(!describe(name).is_empty(), "{name}");
        }
    }

    #[test]
    fn unknown_preset_lists_the_known_ones() {
        let err = by_name("flock-9z").unwrap_err().to_string();
        assert!(err.contains("flock-9z") && err.contains("flock-2d"));
    }
}
