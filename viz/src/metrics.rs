//! `/swarm/metrics`: one tick of the swarm as JSON, for Foxglove's Plot and Raw Message panels
//! (`/swarm/metrics.order_parameter`, `/swarm/metrics.robots[0].bsrt_percent.free`). Each
//! robot's own readings come from its pose; the swarm's flocking metrics are measured on the
//! tick's poses as the run's summary measures them at every step.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use serde::Serialize;
use swarm_common::model::id::RobotId;
use swarm_common::model::state::{Behaviour, Pose};
use swarm_common::run::config::Config;
use swarm_common::run::flocking::{FlockingTrack, order_of};
use swarm_common::run::spectral::LAMBDA2_UP_TO;
use swarm_ipc::wire::PoseMsg;

/// One robot's line of a metrics message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotMetrics {
    /// Its id.
    pub id: u32,
    /// The behaviour of the command that brought it to this tick.
    pub behaviour: &'static str,
    /// Its behavioural-state residency time so far, percent of its steps, by behaviour.
    pub bsrt_percent: BTreeMap<&'static str, f64>,
    /// Its nearest peer at the step before, metres (`null` without peers).
    pub near: Option<f64>,
    /// Its farthest peer at the step before, metres.
    pub far: Option<f64>,
    /// Its commanded linear velocity, m/s.
    pub v: f64,
    /// Its commanded angular velocity, rad/s.
    pub omega: f64,
}

/// The closest two robots.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ClosestPair {
    /// The lower id.
    pub a: u32,
    /// The higher id.
    pub b: u32,
    /// Their distance, metres.
    pub distance: f64,
}

/// One tick of the swarm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// The step the robots are at.
    pub tick: u64,
    /// Simulated time, seconds.
    pub t: f64,
    /// Each robot in the roster, by id.
    pub robots: Vec<RobotMetrics>,
    /// Vásárhelyi et al.'s order parameter of the commanded velocities (1: all move the same
    /// way); `null` with fewer than two moving robots.
    pub order_parameter: Option<f64>,
    /// Polarisation of the headings (1: all head the same way).
    pub polarisation: f64,
    /// Connected components of the graph of pairs within the link radius (1: one flock).
    pub components: usize,
    /// That link radius, metres (`r_att`, or `range_m` when robots see no farther).
    pub link_radius_m: f64,
    /// The closest pair.
    pub closest_pair: Option<ClosestPair>,
    /// Pairs closer than two robot radii.
    pub contacts: u64,
    /// The robot radius of contacts, metres.
    pub robot_radius_m: f64,
    /// λ₂ of the same graph: 0 when split, near 0 when about to split.
    pub algebraic_connectivity: Option<f64>,
    /// The tick λ₂ was measured at (it is measured at most once a second above
    /// [`LAMBDA2_EVERY_TICK_UP_TO`] robots, and not above 1,024).
    pub algebraic_connectivity_tick: Option<u64>,
}

/// Up to this many robots λ₂ is measured at every tick.
pub const LAMBDA2_EVERY_TICK_UP_TO: usize = 64;

/// Measures ticks, keeping the last λ₂ of a large swarm between measurements.
#[derive(Debug, Default)]
pub struct Meter {
    lambda2: Option<(u64, f64, Instant)>,
}

impl Meter {
    /// Forgets the last run.
    pub fn clear(&mut self) {
        self.lambda2 = None;
    }

    /// The metrics of `poses` (one per robot in the roster, by id) at `tick`; λ₂ at most once
    /// a second of wall time above [`LAMBDA2_EVERY_TICK_UP_TO`] robots.
    pub fn measure(&mut self, tick: u64, cfg: &Config, poses: &[PoseMsg]) -> Metrics {
        let n = poses.len();
        let due = n <= LAMBDA2_UP_TO
            && self.lambda2.is_none_or(|(_, _, at)| {
                n <= LAMBDA2_EVERY_TICK_UP_TO || at.elapsed() >= Duration::from_secs(1)
            });
        self.measure_with(tick, cfg, poses, due)
    }

    /// [`Self::measure`], λ₂ measured if `due` (an export decides by ticks, so that the same
    /// record makes the same file).
    pub fn measure_with(
        &mut self,
        tick: u64,
        cfg: &Config,
        poses: &[PoseMsg],
        due: bool,
    ) -> Metrics {
        let model = swarm_common::run::sim::model_behaviours(cfg.model);
        let robots: Vec<(RobotId, Pose)> = poses
            .iter()
            .filter_map(|p| RobotId::new(p.id).map(|id| (id, p.state().pose)))
            .collect();
        let link = cfg.link_radius();
        let n = robots.len();
        let due = due && n <= LAMBDA2_UP_TO;
        // λ₂ from the links the track finds for the components, when it is due this tick.
        let mut track = FlockingTrack::new(link, cfg.robot_radius_m).with_lambda_up_to(if due {
            LAMBDA2_UP_TO
        } else {
            0
        });
        track.observe(&robots, |i, j| distance(&robots[i].1, &robots[j].1));
        let summary = track.summary();
        if due {
            self.lambda2 = summary
                .and_then(|s| s.algebraic_connectivity_mean)
                .map(|l| (tick, l, Instant::now()));
        } else if n > LAMBDA2_UP_TO {
            self.lambda2 = None;
        }
        Metrics {
            tick,
            t: tick as f64 * cfg.dt_s,
            robots: poses.iter().map(|p| robot_line(p, model)).collect(),
            order_parameter: order_of(
                poses
                    .iter()
                    .map(|p| (p.v * p.theta.cos(), p.v * p.theta.sin())),
            ),
            polarisation: summary.map_or(0.0, |s| s.polarisation_mean),
            components: summary.map_or(0, |s| s.components_max),
            link_radius_m: link,
            closest_pair: closest(&robots),
            contacts: summary.map_or(0, |s| s.collisions),
            robot_radius_m: cfg.robot_radius_m,
            algebraic_connectivity: self.lambda2.map(|(_, l, _)| l),
            algebraic_connectivity_tick: self.lambda2.map(|(t, _, _)| t),
        }
    }
}

fn distance(a: &Pose, b: &Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

fn robot_line(p: &PoseMsg, model: &[Behaviour]) -> RobotMetrics {
    let total: u64 = p.bsrt.iter().sum();
    let has = p.flags & swarm_ipc::wire::agent_to_world::flags::HAS_SEPARATION != 0;
    RobotMetrics {
        id: p.id,
        behaviour: p.behaviour().name(),
        bsrt_percent: model
            .iter()
            .map(|&b| {
                let share = if total == 0 {
                    0.0
                } else {
                    100.0 * p.bsrt[b.index()] as f64 / total as f64
                };
                (b.name(), share)
            })
            .collect(),
        near: has.then_some(p.nearest),
        far: has.then_some(p.farthest),
        v: p.v,
        omega: p.omega,
    }
}

/// The closest pair, lower id first (every pair: the viewer's process, never the swarm's).
fn closest(robots: &[(RobotId, Pose)]) -> Option<ClosestPair> {
    let mut best: Option<ClosestPair> = None;
    for (i, (a, pa)) in robots.iter().enumerate() {
        for (b, pb) in &robots[i + 1..] {
            let d = distance(pa, pb);
            if best.is_none_or(|c| d < c.distance) {
                let (a, b) = (a.get().min(b.get()), a.get().max(b.get()));
                best = Some(ClosestPair { a, b, distance: d });
            }
        }
    }
    best
}

/// The JSON schema of a metrics message.
pub fn schema() -> serde_json::Value {
    let number = serde_json::json!({"type": ["number", "null"]});
    serde_json::json!({
        "title": "swarm.Metrics",
        "type": "object",
        "properties": {
            "tick": {"type": "integer"},
            "t": {"type": "number", "description": "simulated time, s"},
            "robots": {"type": "array", "items": {"type": "object", "properties": {
                "id": {"type": "integer"},
                "behaviour": {"type": "string"},
                "bsrt_percent": {"type": "object", "additionalProperties": {"type": "number"}},
                "near": number, "far": number,
                "v": {"type": "number", "description": "m/s"},
                "omega": {"type": "number", "description": "rad/s"}
            }}},
            "order_parameter": number,
            "polarisation": {"type": "number"},
            "components": {"type": "integer"},
            "link_radius_m": {"type": "number"},
            "closest_pair": {"type": ["object", "null"], "properties": {
                "a": {"type": "integer"}, "b": {"type": "integer"}, "distance": {"type": "number"}
            }},
            "contacts": {"type": "integer"},
            "robot_radius_m": {"type": "number"},
            "algebraic_connectivity": number,
            "algebraic_connectivity_tick": {"type": ["integer", "null"]}
        }
    })
}
