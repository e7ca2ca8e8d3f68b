//! A configuration as a file: the TOML that `--config` reads and `--print-config` writes. A file
//! starts from a preset and overrides its keys, so the file sits above both the configuration
//! and the presets.

use serde::Deserialize;

use crate::model::gains::Scheduled;
use crate::model::law::Law;
use crate::model::schedule::LinearSchedule;
use crate::model::schedule::Schedule;
use crate::model::sensing::Sensing;
use crate::run::config::{
    CUSTOM, CenterMode, Config, ConfigError, InitialPose, MAX_CONFIG_BYTES, Model, RngMode,
};
use crate::run::preset;

/// The subset of keys a TOML config file may set; everything is optional and applied on top of
/// `preset` (or the default preset).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    preset: Option<String>,
    model: Option<Model>,
    seed: Option<u64>,
    steps: Option<u64>,
    dt_s: Option<f64>,
    sampling_period_s: Option<f64>,
    rng: Option<RngMode>,
    center: Option<CenterMode>,
    #[serde(flatten)]
    gains: Scheduled,
    r_desired: Option<f64>,
    epsilon: Option<f64>,
    v_max: Option<f64>,
    omega_max: Option<f64>,
    wheel_base_m: Option<f64>,
    wheel_speed_max: Option<f64>,
    tau_s: Option<f64>,
    a_max: Option<f64>,
    alpha_max: Option<f64>,
    robot_radius_m: Option<f64>,
    controller: Option<Law>,
    linear: Option<LinearSchedule>,
    schedule: Option<Schedule>,
    sensing: Option<Sensing>,
    robots: Option<Vec<InitialPose>>,
}

/// Heads [`Config::to_toml`]: TOML gives every key after a table header to that table, so a
/// top-level key added at the end silently lands in the last robot. The comment names no table,
/// so a search for one in the text finds only the real headers.
const TOML_NOTE: &str = "# Top-level keys first: TOML gives every key after a table header (a section, or a robot's\n# entry) to that table, not to the swarm.\n";

impl Config {
    /// Parses a TOML config: an optional `preset` key picks the base, every other key overrides
    /// it. `origin` names the text in error messages (usually the file path).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ConfigError> {
        if text.len() > MAX_CONFIG_BYTES {
            return Err(ConfigError::TooLarge {
                origin: origin.to_owned(),
                bytes: text.len(),
            });
        }
        let file: ConfigFile = toml::from_str(text).map_err(|e| {
            let mut message = e.message().replace('\n', " ");
            // serde lists the expected keys only for a table without flattened parts, and the
            // swarm's and a robot's constants are flattened in.
            if message.starts_with("unknown field") && !message.contains("expected") {
                message.push_str(" (every key is one that --print-config writes)");
            }
            ConfigError::Parse {
                origin: origin.to_owned(),
                message,
            }
        })?;
        // `custom` is what `to_toml` writes for a configuration that is no preset: every key is
        // given, so the base hardly matters; it is the default one.
        let custom = file.preset.as_deref().is_none_or(|p| p == CUSTOM);
        let base = if custom {
            preset::DEFAULT
        } else {
            file.preset.as_deref().unwrap_or(preset::DEFAULT)
        };
        let mut cfg = preset::by_name(base)?;
        macro_rules! apply {
            ($($field:ident),*) => { $( if let Some(v) = file.$field { cfg.$field = v; } )* };
        }
        apply!(
            model,
            seed,
            steps,
            dt_s,
            sampling_period_s,
            rng,
            center,
            r_desired,
            epsilon,
            v_max,
            omega_max,
            wheel_base_m,
            wheel_speed_max,
            tau_s,
            a_max,
            alpha_max,
            robot_radius_m,
            controller,
            linear,
            schedule,
            sensing,
            robots
        );
        cfg.gains = cfg.gains.with(&file.gains);
        if custom {
            CUSTOM.clone_into(&mut cfg.preset);
        }
        Ok(cfg)
    }

    /// The configuration as TOML that [`Config::from_toml`] reads back to an equal value. The
    /// top-level keys come first, and a comment says why they must.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("a Config always serializes to TOML");
        format!("{TOML_NOTE}{body}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_config_reads_back_equal() {
        for name in preset::NAMES {
            let cfg = preset::by_name(name).unwrap();
            let back = Config::from_toml(&cfg.to_toml(), "test").unwrap();
            assert_eq!(back, cfg, "{name}");
        }
    }

    #[test]
    fn unknown_key_is_named_in_the_error() {
        let err = Config::from_toml("k4 = 1.0\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("k4"), "{err}");
        assert!(!err.contains('\n'));
    }

    #[test]
    fn file_overrides_apply_on_top_of_the_preset() {
        let cfg =
            Config::from_toml("preset = \"flock-2a\"\nseed = 9\nr_rep = 16.0\n", "t").unwrap();
        assert_eq!(cfg.preset, "flock-2a");
        assert_eq!(
            (cfg.seed, cfg.gains.r_rep, cfg.gains.r_att),
            (9, 16.0, 23.0)
        );
    }

    #[test]
    fn issue_23_the_flattened_constants_read_and_write_as_top_level_and_robot_keys() {
        let text = "preset = \"flock-2d\"\nk3 = 3.0\n[schedule.repulsion]\nr_rep = 16.0\n\
                    [[robots]]\nx = 0.0\ny = 10.0\nk1 = 4.0\n[[robots]]\nx = 1.0\ny = 0.0\n";
        let cfg = Config::from_toml(text, "t").unwrap();
        assert_eq!((cfg.gains.k3, cfg.gains.k1), (3.0, 2.0));
        assert_eq!(cfg.robots[0].own.k1, Some(4.0));
        assert!(cfg.robots[1].own.is_empty());
        assert_eq!(Config::from_toml(&cfg.to_toml(), "t").unwrap(), cfg);
        for (bad, key) in [
            ("k9 = 1.0\n", "k9"),
            ("[[robots]]\nx = 0.0\ny = 0.0\nk4 = 1.0\n", "k4"),
            ("[schedule.free]\nk_random = 3.0\n", "k_random"),
        ] {
            let err = Config::from_toml(bad, "t").unwrap_err().to_string();
            assert!(err.contains(key) && err.contains("unknown field"), "{err}");
        }
    }
}
