//! The run configuration: every parameter of every model, where it comes from (a preset, a TOML
//! file, command-line overrides) and the rules it must obey.
//!
//! One flat struct on purpose: `--print-config` writes it as TOML and `--config` reads the same
//! keys back, so any run can be written down, edited and replayed. Keys a model does not use are
//! kept (and ignored by that model) so that switching `model` in a file needs no other edit.

use serde::{Deserialize, Serialize};

use crate::model::gains::{Gain, Gains, Scheduled};
use crate::model::law::Law;
use crate::model::params::ModelParams;
use crate::model::schedule::LinearSchedule;
use crate::model::schedule::Schedule;
use crate::model::sensing::Sensing;

mod error;
mod keys;
mod layout;
mod sensing;

pub use error::{ConfigError, PresetError};
pub use keys::NumericKey;
pub(crate) use layout::dissertation_star;
pub use layout::{circle_starts, ring_layout, sunflower_layout};
// The model's own modes, named here too because a configuration is where a user meets them.
pub use crate::model::mode::{CenterMode, Model};

/// Where the free-action random numbers come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RngMode {
    /// One MT19937 stream shared by all robots in robot order, seeded like `rand('twister', s)`:
    /// the original program's stream. Only the in-process backend can provide it.
    Dissertation,
    /// Each robot owns a stream derived from (seed, robot id), so any process can step it.
    PerRobot,
}

impl RngMode {
    /// The name used in configs, JSON and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Self::Dissertation => "dissertation",
            Self::PerRobot => "per-robot",
        }
    }
}

/// A robot's starting pose, metres and radians in the inertial frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialPose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from +x.
    #[serde(default)]
    pub theta: f64,
    /// This robot's own K1, K2, K3, `K_random`, `r_rep` and `r_att`, where they differ from
    /// the swarm's (a heterogeneous swarm, §5.1): keys of the robot's entry.
    #[serde(flatten)]
    pub own: Scheduled,
    /// Its own control law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Law>,
    /// The program `--spawn-agents` starts for this robot instead of `swarm-agent` (or
    /// `--agent-exe`): one swarm of built-in and custom robots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<String>,
}

impl InitialPose {
    /// A robot at `(x, y)` heading `theta`, with the swarm's parameters.
    pub fn at(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta,
            ..Self::default()
        }
    }

    /// Whether this robot overrides any of the swarm's parameters.
    pub fn overrides(&self) -> bool {
        !self.own.is_empty() || self.controller.is_some()
    }
}

/// The full, effective configuration of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The preset this configuration started from (informational).
    pub preset: String,
    /// The model simulated.
    pub model: Model,
    /// Seed of the free-action random numbers.
    pub seed: u64,
    /// Number of integration steps; the trajectory has `steps + 1` poses per robot.
    pub steps: u64,
    /// Integration step `T`, seconds.
    pub dt_s: f64,
    /// Sample-and-hold period `T_sampling`, seconds; a whole multiple of `dt_s`.
    pub sampling_period_s: f64,
    /// Source of the free-action random numbers.
    pub rng: RngMode,
    /// How subswarm centres are computed (flock model).
    pub center: CenterMode,
    /// K1, K2, K3, `K_random`, `r_rep` and `r_att`: top-level keys of the file.
    #[serde(flatten)]
    pub gains: Gains,
    /// Desired separation `r_d`, metres (pair).
    pub r_desired: f64,
    /// Tolerance `ε`, metres (pair: free action inside `r_d ± ε`; apf-attract: goal precision).
    pub epsilon: f64,
    /// The largest linear speed a robot can drive, m/s: commands beyond it are saturated
    /// (a real robot's limit, §5.1). 0: unlimited, the dissertation's pure kinematics.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub v_max: f64,
    /// The largest turn rate, rad/s; 0: unlimited.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub omega_max: f64,
    /// Distance between a robot's wheels, metres (the wheel model).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wheel_base_m: f64,
    /// Largest speed of either wheel, m/s (0: no wheel model).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wheel_speed_max: f64,
    /// Time constant of the first-order velocity response, seconds (0: the robot drives its
    /// command at once, as the dissertation's kinematics do).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tau_s: f64,
    /// The largest linear acceleration, m/s²: the driven speed changes by at most `a_max·dt`
    /// a step (0: unlimited). With `alpha_max`, the first body with inertia, §5.1's "true
    /// dynamic model".
    #[serde(default, skip_serializing_if = "is_zero")]
    pub a_max: f64,
    /// The largest angular acceleration, rad/s² (0: unlimited).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub alpha_max: f64,
    /// A robot's radius for counting collisions (two robots closer than twice it touch),
    /// metres; the model's robots are points, so it changes no trajectory.
    #[serde(
        default = "default_robot_radius",
        skip_serializing_if = "is_default_robot_radius"
    )]
    pub robot_radius_m: f64,
    /// The swarm's control law (flock model): `lee` (the dissertation's), `linear`, `additive`.
    #[serde(default, skip_serializing_if = "Law::is_default")]
    pub controller: Law,
    /// The linear law's gains per behaviour (absent: `k1`, `k2` in every behaviour).
    #[serde(default, skip_serializing_if = "LinearSchedule::is_empty")]
    pub linear: LinearSchedule,
    /// K1, K2, K3, `r_rep` and `r_att` per behaviour (flock; absent: a robot's own in every
    /// behaviour).
    #[serde(default, skip_serializing_if = "Schedule::is_empty")]
    pub schedule: Schedule,
    /// What robots perceive of their peers (absent: everything, exactly, at once).
    #[serde(default, skip_serializing_if = "Sensing::is_ideal")]
    pub sensing: Sensing,
    /// Initial poses, robot ids 1, 2, … in order.
    pub robots: Vec<InitialPose>,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The robot radius collisions are counted with unless a configuration says otherwise: a small
/// laboratory robot.
pub const DEFAULT_ROBOT_RADIUS_M: f64 = 0.5;

fn default_robot_radius() -> f64 {
    DEFAULT_ROBOT_RADIUS_M
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_default_robot_radius(v: &f64) -> bool {
    *v == DEFAULT_ROBOT_RADIUS_M
}

/// The largest swarm a configuration may describe: what the in-process simulator runs (with a
/// sensing range, which lets it find each robot's neighbours on a grid; without one, every
/// robot measures every other at every step, 10^10 distances a step at this bound).
pub const MAX_ROBOTS: usize = 100_000;

/// The largest swarm of processes, one agent process per robot, and the largest one shared
/// memory carries to a monitor: the doorbell's page and the wire's rosters are sized for it.
pub const MAX_PROCESS_ROBOTS: usize = 4096;

/// The preset name of a configuration that is no preset.
pub const CUSTOM: &str = "custom";

/// Most steps a run may have: 10^9 (115 days of simulated time at `T = 0.01 s`); more is a
/// typo, not an experiment, and would run for years.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// Longest `dt_s` or `sampling_period_s`: an hour a step. Beyond it, one step of a robot at any
/// speed can carry it farther than the world believes a robot goes (the processes backend
/// quarantines such poses, the in-process one would not: both refuse the configuration).
pub const MAX_PERIOD_S: f64 = 3600.0;

/// Farthest a robot may start from the origin on either axis, metres: a plane of two million
/// kilometres a side. Sums of positions (centroids, extents) stay finite far beyond it.
pub const MAX_START_M: f64 = 1e6;

/// Largest configuration text read (a 4,096-robot configuration is about 300 KiB, a
/// 100,000-robot one about 8 MiB).
pub const MAX_CONFIG_BYTES: usize = 16 << 20;

impl Config {
    /// Re-lays the swarm for `count` robots (the `--robots` flag). Keeps the preset's poses when
    /// the count is unchanged; otherwise the flock model uses [`sunflower_layout`], the APF models
    /// spread the starts evenly on the preset's circle, and the pair model refuses.
    pub fn set_robot_count(&mut self, count: usize) -> Result<(), ConfigError> {
        if count == 0 {
            return Err(ConfigError::RobotCount {
                count,
                rule: "a swarm needs at least 1 robot".to_owned(),
            });
        }
        if count > MAX_ROBOTS {
            return Err(ConfigError::RobotCount {
                count,
                rule: format!("at most {MAX_ROBOTS} robots are supported"),
            });
        }
        if count == self.robots.len() {
            return Ok(());
        }
        self.robots = match self.model {
            Model::Flock => sunflower_layout(count, 0.5 * (self.gains.r_rep + self.gains.r_att)),
            Model::Pair => {
                return Err(ConfigError::RobotCount {
                    count,
                    rule: "the pair model (Article 1) has exactly 2 robots".to_owned(),
                });
            }
            Model::ApfAttract | Model::ApfRepulse => {
                let radius = self.robots.first().map_or(1.0, |p| p.x.hypot(p.y));
                circle_starts(count, radius)
            }
        };
        Ok(())
    }

    /// Sets the duration in simulated seconds (the `--tmax` flag): `steps = tmax / dt_s`, taken
    /// as MATLAB's `for k = 1:tmax/T` does (whole steps, rounding away float noise below 1e-9).
    pub fn set_tmax(&mut self, tmax_s: f64) -> Result<(), ConfigError> {
        finite("tmax", tmax_s)?;
        let ratio = tmax_s / self.dt_s;
        let nearest = ratio.round();
        let steps = if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
            nearest
        } else {
            ratio.floor()
        };
        if steps < 1.0 || steps.is_nan() {
            return Err(ConfigError::TmaxTooShort {
                tmax: tmax_s,
                dt: self.dt_s,
            });
        }
        if steps > MAX_STEPS as f64 {
            return Err(ConfigError::TooManySteps(crate::usage::number(steps)));
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        {
            self.steps = steps as u64;
        }
        Ok(())
    }

    /// The number of steps between two samples of the sample-and-hold (1 = every step).
    pub fn hold_steps(&self) -> u64 {
        let ratio = (self.sampling_period_s / self.dt_s).round();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let steps = ratio as u64;
        steps.max(1)
    }

    /// Refuses a swarm larger than processes run ([`MAX_PROCESS_ROBOTS`]).
    pub fn check_processes(&self) -> Result<(), ConfigError> {
        let count = self.robots.len();
        if count > MAX_PROCESS_ROBOTS {
            return Err(ConfigError::RobotCount {
                count,
                rule: format!(
                    "a swarm of processes has at most {MAX_PROCESS_ROBOTS} robots, one process each (in-process runs take up to {MAX_ROBOTS})"
                ),
            });
        }
        Ok(())
    }

    /// Checks every rule; a configuration that passes can be simulated without a panic.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.steps == 0 {
            return Err(ConfigError::ZeroSteps);
        }
        if self.steps > MAX_STEPS {
            return Err(ConfigError::TooManySteps(self.steps.to_string()));
        }
        positive("dt_s", self.dt_s)?;
        positive("sampling_period_s", self.sampling_period_s)?;
        for (name, value) in [
            ("dt_s", self.dt_s),
            ("sampling_period_s", self.sampling_period_s),
        ] {
            if value > MAX_PERIOD_S {
                return Err(ConfigError::OutOfRange {
                    name,
                    value,
                    rule: "at most 3600 s (an hour a step)",
                });
            }
        }
        let ratio = self.sampling_period_s / self.dt_s;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-9 * ratio {
            return Err(ConfigError::SamplingNotMultiple {
                sampling: self.sampling_period_s,
                dt: self.dt_s,
            });
        }
        check_gains(&ModelParams::from(self))?;
        for (name, value) in self.linear.given() {
            positive(name, value)?;
        }
        self.check_schedule()?;
        positive("r_desired", self.r_desired)?;
        non_negative("epsilon", self.epsilon)?;
        non_negative("v_max", self.v_max)?;
        non_negative("omega_max", self.omega_max)?;
        non_negative("robot_radius_m", self.robot_radius_m)?;
        non_negative("wheel_base_m", self.wheel_base_m)?;
        non_negative("wheel_speed_max", self.wheel_speed_max)?;
        non_negative("tau_s", self.tau_s)?;
        non_negative("a_max", self.a_max)?;
        non_negative("alpha_max", self.alpha_max)?;
        if self.wheel_speed_max > 0.0 && self.wheel_base_m == 0.0 {
            return Err(ConfigError::OutOfRange {
                name: "wheel_base_m",
                value: 0.0,
                rule: "greater than 0 when wheel_speed_max is set (the wheel model needs it)",
            });
        }
        self.sensing.validate(self.steps)?;
        let count = self.robots.len();
        if count == 0 || count > MAX_ROBOTS {
            return Err(ConfigError::RobotCount {
                count,
                rule: format!("a swarm has between 1 and {MAX_ROBOTS} robots"),
            });
        }
        if self.model == Model::Pair && count != 2 {
            return Err(ConfigError::RobotCount {
                count,
                rule: "the pair model (Article 1) has exactly 2 robots".to_owned(),
            });
        }
        for (i, p) in self.robots.iter().enumerate() {
            let id = crate::model::id::RobotId::from_index(i);
            if !(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()) {
                return Err(ConfigError::PoseNotFinite {
                    id,
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                });
            }
            if let Some(value) = [p.x, p.y].into_iter().find(|v| v.abs() > MAX_START_M) {
                return Err(ConfigError::Robot {
                    id,
                    source: Box::new(ConfigError::OutOfRange {
                        name: "start x or y",
                        value,
                        rule: "within ±1,000,000 m of the origin",
                    }),
                });
            }
            if p.overrides() {
                check_gains(&self.params_of(id)).map_err(|e| ConfigError::Robot {
                    id,
                    source: Box::new(e),
                })?;
            }
        }
        Ok(())
    }

    /// The parameters robot `id` steps with: the swarm's, with the robot's own overrides.
    pub fn params_of(&self, id: crate::model::id::RobotId) -> ModelParams {
        let mut p = ModelParams::from(self);
        if let Some(r) = self.robots.get(id.index()) {
            p.override_with(&r.own);
            p.law = r.controller.unwrap_or(p.law);
        }
        p
    }

    /// The metrics of a run of this configuration: the dissertation's, and for the interacting
    /// models the flocking metrics, with `r_att` as the link radius (the distance up to which a
    /// robot is held by its peers; the pair model's is its outer band), or the sensing range
    /// when there is one.
    pub fn swarm_metrics(&self) -> crate::run::metrics::SwarmMetrics {
        let m = crate::run::metrics::SwarmMetrics::new(self.robots.len(), self.r_conv(), self.dt_s);
        if self.model.is_interacting() {
            m.with_flocking(self.link_radius(), self.robot_radius_m)
        } else {
            m
        }
    }

    /// The behaviour bands `(inner, outer)` the monitor, the figures and the viewer draw:
    /// `r_rep`/`r_att`, or `r_d ∓ ε` for the pair model.
    pub fn bands(&self) -> (f64, f64) {
        if self.model == Model::Pair {
            (self.r_desired - self.epsilon, self.r_desired + self.epsilon)
        } else {
            (self.gains.r_rep, self.gains.r_att)
        }
    }

    /// The radius within which two robots count as linked in the flocking metrics.
    pub fn link_radius(&self) -> f64 {
        if self.model == Model::Pair {
            self.r_desired + self.epsilon
        } else if self.sensing.range_m > 0.0 {
            // Robots that cannot see each other are not linked, whatever the model would do.
            self.sensing.range_m
        } else {
            self.gains.r_att
        }
    }

    /// Whether any robot overrides the swarm's parameters.
    pub fn is_heterogeneous(&self) -> bool {
        self.robots.iter().any(InitialPose::overrides)
    }

    /// The swarm's convergence radius `r_conv = (M−1)/M · r_att` (chapter 4), or for the pair
    /// model half the outer band radius, the circle code A.1 draws.
    pub fn r_conv(&self) -> f64 {
        if self.model == Model::Pair {
            0.5 * (self.r_desired + self.epsilon)
        } else {
            let m = self.robots.len() as f64;
            (m - 1.0) / m * self.gains.r_att
        }
    }
}

/// The rules every set of gains and radii keeps, the swarm's and each robot's.
impl Config {
    /// Every scheduled constant is one its key may hold, and no robot in any behaviour has its
    /// `r_rep` beyond its `r_att`.
    fn check_schedule(&self) -> Result<(), ConfigError> {
        if self.schedule.is_empty() {
            return Ok(());
        }
        if self.model != Model::Flock {
            return Err(ConfigError::ScheduleNeedsFlock {
                model: self.model.name(),
            });
        }
        for (name, gain, value) in self.schedule.given() {
            if gain == Gain::KRandom {
                return Err(ConfigError::OutOfRange {
                    name,
                    value,
                    rule: "absent: free action's step is a robot's own, never a behaviour's",
                });
            }
            if gain.is_positive() {
                positive(name, value)?;
            } else {
                non_negative(name, value)?;
            }
        }
        for id in crate::model::id::RobotId::all(self.robots.len()) {
            let own = self.params_of(id);
            for b in crate::model::schedule::BEHAVIOURS {
                let p = own.scheduled(&self.schedule, b);
                if p.gains.r_rep > p.gains.r_att {
                    return Err(ConfigError::Robot {
                        id,
                        source: Box::new(ConfigError::ScheduledRadii {
                            behaviour: b.name(),
                            r_rep: p.gains.r_rep,
                            r_att: p.gains.r_att,
                        }),
                    });
                }
            }
        }
        Ok(())
    }
}

fn check_gains(p: &ModelParams) -> Result<(), ConfigError> {
    for g in Gain::ALL {
        if g.is_positive() {
            positive(g.key(), g.of(&p.gains))?;
        } else {
            non_negative(g.key(), g.of(&p.gains))?;
        }
    }
    if p.model != Model::Flock && p.law != Law::Lee {
        return Err(ConfigError::LawNeedsFlock {
            law: p.law.name(),
            model: p.model.name(),
        });
    }
    if p.model == Model::Flock && p.gains.r_rep > p.gains.r_att {
        return Err(ConfigError::RepulsionBeyondAttraction {
            r_rep: p.gains.r_rep,
            r_att: p.gains.r_att,
        });
    }
    Ok(())
}

fn finite(name: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::NotFinite { name, value })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), ConfigError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value,
            rule: "greater than 0",
        })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), ConfigError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value,
            rule: "0 or greater",
        })
    }
}

/// A robot's step reads the run's parameters as [`ModelParams`], cut once per run.
impl From<&Config> for ModelParams {
    fn from(c: &Config) -> Self {
        Self {
            model: c.model,
            center: c.center,
            dt_s: c.dt_s,
            hold_steps: c.hold_steps(),
            gains: c.gains,
            r_desired: c.r_desired,
            epsilon: c.epsilon,
            v_max: c.v_max,
            omega_max: c.omega_max,
            wheel_base_m: c.wheel_base_m,
            wheel_speed_max: c.wheel_speed_max,
            tau_s: c.tau_s,
            a_max: c.a_max,
            alpha_max: c.alpha_max,
            law: c.controller,
            linear: c.linear,
            schedule: (!c.schedule.is_empty()).then_some(c.schedule),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::preset;

    #[test]
    fn repulsion_beyond_attraction_is_refused() {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.gains.r_rep = 30.0;
        let err = cfg.validate().unwrap_err().to_string();
        assert!(
            err.contains("r_rep = 30") && err.contains("r_att = 25"),
            "{err}"
        );
    }

    #[test]
    fn negative_and_non_finite_gains_are_refused() {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.gains.k2 = -1.0;
        assert!(cfg.validate().unwrap_err().to_string().contains("k2 = -1"));
        cfg.gains.k2 = f64::NAN;
        assert!(cfg.validate().unwrap_err().to_string().contains("k2 = NaN"));
    }

    #[test]
    fn issue_12_a_sunflower_start_puts_every_nearest_neighbour_in_the_free_band() {
        for n in [2, 3, 5, 6, 16, 64, 256, 1024] {
            let pts = sunflower_layout(n, 20.0);
            for (i, p) in pts.iter().enumerate() {
                let nearest = pts
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, q)| (p.x - q.x).hypot(p.y - q.y))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    (15.0..25.0).contains(&nearest),
                    "{n} robots: robot {i}'s nearest neighbour is {nearest} m away"
                );
            }
        }
    }

    #[test]
    fn ring_layout_for_four_is_the_dissertation_start_up_to_rounding() {
        let ring = ring_layout(4, preset::DISSERTATION_SPACING_M);
        let want = [(0.0, 10.0), (10.0, 0.0), (0.0, -10.0), (-10.0, 0.0)];
        for (p, (x, y)) in ring.iter().zip(want) {
            assert!((p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9, "{p:?}");
        }
    }

    #[test]
    fn tmax_maps_to_whole_steps() {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.set_tmax(30.0).unwrap();
        assert_eq!(cfg.steps, 3000);
        cfg.set_tmax(0.025).unwrap();
        assert_eq!(cfg.steps, 2);
        assert!(cfg.set_tmax(0.001).is_err());
    }
}
