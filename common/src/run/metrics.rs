//! Run metrics, accumulated step by step so a live swarm can show them and a finished run can
//! report them: behavioural-state residency time (BSRT), separations, switching and cohesion.
//!
//! Counting follows the original code (docs/ORIGINAL.md §2–3) so the numbers compare with the
//! dissertation's tables: BSRT counts the stored state of steps `0..steps` (a placeholder "free"
//! at step 0, then the decisions of steps `0..steps-1`, the last decision not counted), and
//! separations are measured at the positions of steps `0..steps` (the final pose never).

use serde::Serialize;

use crate::model::controller::norm;
use crate::model::geometry::{Position, distance};
use crate::model::id::{IdVec, RobotId};
use crate::model::potential::Separation;
use crate::model::state::{Behaviour, Pose};

/// Running minimum and maximum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct MinMax {
    /// Smallest value seen (`+∞` when empty).
    pub min: f64,
    /// Largest value seen (`−∞` when empty).
    pub max: f64,
}

impl Default for MinMax {
    fn default() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl MinMax {
    fn add(&mut self, s: Separation) {
        self.min = self.min.min(s.nearest);
        self.max = self.max.max(s.farthest);
    }

    /// `(min, max)`, or `None` if nothing was added.
    pub fn get(&self) -> Option<(f64, f64)> {
        (self.min <= self.max).then_some((self.min, self.max))
    }
}

/// One robot's accumulated metrics.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct RobotMetrics {
    counts: [u64; 4],
    stored: Behaviour,
    last_decision: Option<Behaviour>,
    switches: u64,
    first_free: Option<u64>,
    overall: MinMax,
    own_post: MinMax,
    dissertation_post: MinMax,
    max_center_distance: f64,
    /// Largest commanded linear speed, m/s (unknown when rebuilt from a record).
    max_commanded_v: Option<f64>,
    /// Largest distance moved in one step, metres.
    max_step: f64,
    /// The last pose observed, and its step.
    last: Option<(u64, Position)>,
}

impl Default for RobotMetrics {
    fn default() -> Self {
        Self {
            counts: [0; 4],
            stored: Behaviour::Free,
            last_decision: None,
            switches: 0,
            first_free: None,
            overall: MinMax::default(),
            own_post: MinMax::default(),
            dissertation_post: MinMax::default(),
            max_center_distance: 0.0,
            max_commanded_v: None,
            max_step: 0.0,
            last: None,
        }
    }
}

impl RobotMetrics {
    /// Adds step `k` of this robot: its separations at `k`, the behaviour that moves it from `k`
    /// to `k + 1`, and whether C.1's post-delay window is open. An agent keeps its own counters
    /// with this (window closed); [`SwarmMetrics::observe`] calls it for every robot.
    pub fn record(
        &mut self,
        k: u64,
        separation: Option<Separation>,
        behaviour: Behaviour,
        window: bool,
    ) {
        if let Some(s) = separation {
            self.overall.add(s);
            if self.first_free.is_some_and(|d| d < k) {
                self.own_post.add(s);
            }
            if window {
                self.dissertation_post.add(s);
            }
        }
        self.counts[self.stored.index()] += 1;
        self.stored = behaviour;
        if self.last_decision.is_some_and(|b| b != behaviour) {
            self.switches += 1;
        }
        self.last_decision = Some(behaviour);
        if behaviour == Behaviour::Free && self.first_free.is_none() {
            self.first_free = Some(k);
        }
    }

    /// Counters that continue from an earlier life of the robot (a rejoin): its BSRT counts,
    /// switches and the behaviour it was in.
    pub fn resume(counts: [u64; 4], switches: u64, behaviour: Behaviour) -> Self {
        Self {
            counts,
            switches,
            stored: behaviour,
            last_decision: Some(behaviour),
            ..Self::default()
        }
    }

    /// BSRT counts per behaviour, indexed by [`Behaviour::index`].
    pub fn counts(&self) -> [u64; 4] {
        self.counts
    }

    /// How often the behaviour changed between consecutive decisions (interstate chattering,
    /// chapter 4.14).
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// The step of the robot's own first free-action decision.
    pub fn first_free(&self) -> Option<u64> {
        self.first_free
    }

    /// The behaviour decided last, if any.
    pub fn last_decision(&self) -> Option<Behaviour> {
        self.last_decision
    }

    /// Overall separations.
    pub fn overall(&self) -> MinMax {
        self.overall
    }

    /// Farthest distance from the swarm centre seen.
    pub fn max_center_distance(&self) -> f64 {
        self.max_center_distance
    }

    /// Records its observation `o` of `frame`'s step: what [`SwarmMetrics::observe`] records
    /// of each robot present, and the simulator of each robot it steps, on the robot's thread.
    /// Gives its distance from the centre and, from [`Self::reach`], the farthest before it.
    pub(crate) fn observe(&mut self, frame: &StepFrame, o: &Observation) -> (f64, f64) {
        self.record(frame.k, o.separation, o.behaviour, frame.window);
        self.track_speed(frame.k, o.pose.position(), o.commanded_v);
        let d = frame.distance(o.pose);
        (d, self.reach(d))
    }

    /// Takes distance `d` from the centre in, and gives the farthest before it (to put back
    /// with [`Self::unreach`] if the step's centre turns out to be another).
    pub(crate) fn reach(&mut self, d: f64) -> f64 {
        let before = self.max_center_distance;
        self.max_center_distance = before.max(d);
        before
    }

    /// Puts back the farthest distance from the centre that [`Self::reach`] gave.
    pub(crate) fn unreach(&mut self, before: f64) {
        self.max_center_distance = before;
    }

    /// Notes the robot at `at` at step `k`, moving on at commanded speed `commanded_v`: the
    /// actual speed is measured from consecutive poses, whatever the robot claims.
    fn track_speed(&mut self, k: u64, at: Position, commanded_v: Option<f64>) {
        if let Some(v) = commanded_v {
            self.max_commanded_v = Some(self.max_commanded_v.unwrap_or(0.0).max(v.abs()));
        }
        if let Some((prev_k, prev)) = self.last
            && prev_k + 1 == k
        {
            self.max_step = self.max_step.max(distance(prev, at));
        }
        self.last = Some((k, at));
    }
}

/// Swarm cohesion against the convergence radius.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
struct Cohesion {
    steps: u64,
    within: u64,
    sum_radius: f64,
    max_radius: f64,
    first_within: Option<u64>,
    max_after_first_within: f64,
    last_radius: f64,
    last_center: Position,
    /// The first step measured, and the last with a robot beyond `r_conv`.
    first_step: Option<u64>,
    last_outside: Option<u64>,
}

/// What recording step `k` of a robot takes besides its own observation, found once for the
/// step: a robot's record needs nothing of the others', so the robots can be recorded in
/// parts, each on the thread that stepped them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepFrame {
    k: u64,
    /// Whether C.1's post-delay window is open.
    window: bool,
    /// The centre of the robots present.
    center: Position,
}

impl StepFrame {
    /// The same step's frame about the centre of `positions` (the robots present once some
    /// turned out not to be), or `None` if there are none.
    pub(crate) fn recentered(self, positions: impl IntoIterator<Item = Position>) -> Option<Self> {
        let center = centre(positions)?;
        Some(Self { center, ..self })
    }

    /// How far `pose` is from the centre.
    pub(crate) fn distance(&self, pose: Pose) -> f64 {
        norm(pose.x - self.center.x, pose.y - self.center.y)
    }
}

/// The mean of `positions`, summed in their order; `None` if there are none.
fn centre(positions: impl IntoIterator<Item = Position>) -> Option<Position> {
    let (mut sx, mut sy, mut m) = (0.0, 0.0, 0.0);
    for p in positions {
        sx += p.x;
        sy += p.y;
        m += 1.0;
    }
    (m != 0.0).then(|| Position::new(sx / m, sy / m))
}

/// The metrics of a whole swarm.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct SwarmMetrics {
    robots: IdVec<RobotMetrics>,
    r_conv: f64,
    dt_s: f64,
    /// Order, collisions, separation and components (interacting models).
    flocking: Option<crate::run::flocking::FlockingTrack>,
    /// The robots present at the step being observed (kept for its allocation).
    #[serde(skip)]
    present: Vec<(RobotId, Pose)>,
    cohesion: Cohesion,
    steps: u64,
}

/// One robot's entry to [`SwarmMetrics::observe`]: its pose at step `k`, its separations at step
/// `k` and the behaviour it decided (or held) at step `k`.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// Pose at step `k`.
    pub pose: Pose,
    /// Nearest and farthest peer at step `k`.
    pub separation: Option<Separation>,
    /// Behaviour that moved it from `k` to `k + 1`.
    pub behaviour: Behaviour,
    /// The linear speed commanded from `k` to `k + 1` (before any limit), m/s; `None` where
    /// it is not known (a record keeps poses, not commands).
    pub commanded_v: Option<f64>,
}

impl SwarmMetrics {
    /// Empty metrics for `count` robots, convergence radius `r_conv` and integration step
    /// `dt_s` (speeds are measured from the poses of consecutive steps).
    pub fn new(count: usize, r_conv: f64, dt_s: f64) -> Self {
        Self {
            robots: IdVec::filled(count, RobotMetrics::default()),
            r_conv,
            dt_s,
            flocking: None,
            present: Vec::with_capacity(count),
            cohesion: Cohesion::default(),
            steps: 0,
        }
    }

    /// Also measures the flocking metrics ([`crate::run::flocking`]): links up to `link_radius_m`,
    /// robots of radius `robot_radius_m`.
    #[must_use]
    pub fn with_flocking(mut self, link_radius_m: f64, robot_radius_m: f64) -> Self {
        self.flocking = Some(crate::run::flocking::FlockingTrack::new(
            link_radius_m,
            robot_radius_m,
        ));
        self
    }

    /// Adds step `k`; `obs` holds every robot in id order.
    pub fn observe(&mut self, k: u64, obs: &[Observation]) {
        debug_assert_eq!(obs.len(), self.robots.len());
        self.observe_with(k, |id| obs.get(id.index()).copied());
        self.observe_flocking();
    }

    /// Adds step `k` of a swarm some of whose robots were absent (evicted, not yet rejoined):
    /// `obs[i]` is `None` for those; their counters stand still.
    pub fn observe_partial(&mut self, k: u64, obs: &IdVec<Option<Observation>>) {
        debug_assert_eq!(obs.len(), self.robots.len());
        self.observe_with(k, |id| obs.get(id).copied().flatten());
        self.observe_flocking();
    }

    /// The flocking metrics of the robots [`Self::observe_with`] found present.
    fn observe_flocking(&mut self) {
        let Some(f) = &mut self.flocking else { return };
        let present = &self.present;
        f.observe(present, |i, j| {
            distance(present[i].1.position(), present[j].1.position())
        });
    }

    /// How many robots these are the metrics of.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Takes the flocking metrics out, for a caller that measures them elsewhere (the world,
    /// on a thread of its own, from [`Self::present`]); [`Self::put_flocking`] puts them back.
    pub fn take_flocking(&mut self) -> Option<crate::run::flocking::FlockingTrack> {
        self.flocking.take()
    }

    /// Puts back the flocking metrics [`Self::take_flocking`] took.
    pub fn put_flocking(&mut self, track: crate::run::flocking::FlockingTrack) {
        self.flocking = Some(track);
    }

    /// The robots present at the step observed last, with their poses, in id order.
    pub fn present(&self) -> &[(RobotId, Pose)] {
        &self.present
    }

    /// The flocking metrics, if measured.
    pub fn flocking_summary(&self) -> Option<crate::run::flocking::FlockingSummary> {
        self.flocking
            .as_ref()
            .and_then(crate::run::flocking::FlockingTrack::summary)
    }

    fn observe_with(&mut self, k: u64, obs: impl Fn(RobotId) -> Option<Observation>) {
        self.present.clear();
        let present = RobotId::all(self.robots.len()).filter_map(&obs);
        let Some(frame) = self.frame(k, present.map(|o| o.pose.position())) else {
            return;
        };
        let mut radius = 0.0f64;
        for (id, r) in self.robots.iter_mut() {
            let Some(o) = obs(id) else { continue };
            self.present.push((id, o.pose));
            radius = radius.max(r.observe(&frame, &o).0);
        }
        self.close(&frame, radius);
    }

    /// The frame of step `k` whose robots present stand at `positions`, in id order; `None`
    /// when none is present (the step is then not counted).
    pub(crate) fn frame(
        &self,
        k: u64,
        positions: impl IntoIterator<Item = Position>,
    ) -> Option<StepFrame> {
        // C.1's "post-delay" window belongs to the LAST robot's first free action, for every
        // robot (docs/ORIGINAL.md §2); it opens at the step after that decision.
        let window = self
            .robots
            .values()
            .last()
            .and_then(|r| r.first_free)
            .is_some_and(|d| d < k);
        let center = centre(positions)?;
        Some(StepFrame { k, window, center })
    }

    /// Every robot's metrics, in id order, to record a step's robots in parts (each with
    /// [`RobotMetrics::observe`] and [`RobotMetrics::reach`]).
    pub(crate) fn robots_mut(&mut self) -> &mut [RobotMetrics] {
        self.robots.values_mut()
    }

    /// Ends a step whose robots were recorded in parts: `step` is its frame and the farthest
    /// of them from the centre (`None`: no robot was in, and the step is not counted),
    /// `present` the robots present and their poses (swapped in, the allocation swapped out),
    /// and the flocking metrics are measured if they are here.
    pub(crate) fn recorded(
        &mut self,
        step: Option<(StepFrame, f64)>,
        present: &mut Vec<(RobotId, Pose)>,
    ) {
        std::mem::swap(&mut self.present, present);
        if let Some((frame, radius)) = step {
            self.close(&frame, radius);
        }
        self.observe_flocking();
    }

    /// The swarm's counters of `frame`'s step, whose robots lie within `radius` of the centre.
    fn close(&mut self, frame: &StepFrame, radius: f64) {
        let k = frame.k;
        let c = &mut self.cohesion;
        c.steps += 1;
        c.sum_radius += radius;
        c.max_radius = c.max_radius.max(radius);
        c.first_step.get_or_insert(k);
        if radius <= self.r_conv {
            c.within += 1;
            c.first_within.get_or_insert(k);
        } else {
            c.last_outside = Some(k);
        }
        if c.first_within.is_some() {
            c.max_after_first_within = c.max_after_first_within.max(radius);
        }
        c.last_radius = radius;
        c.last_center = frame.center;
        self.steps += 1;
    }

    /// Per-robot metrics, in id order.
    pub fn robots(&self) -> &IdVec<RobotMetrics> {
        &self.robots
    }

    /// Steps observed.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The per-robot summary in the dissertation's conventions. `names` are the behaviours the
    /// model has, in the order they are reported.
    pub fn robot_summary(
        &self,
        id: RobotId,
        names: &[Behaviour],
        interacting: bool,
    ) -> RobotSummary {
        let r = &self.robots[id];
        // The robot's own steps: fewer than the run's if it was evicted for a while.
        let total = r.counts.iter().sum::<u64>().max(1) as f64;
        let mut counts = BsrtCounts::default();
        let mut percent = BsrtPercent::default();
        for &b in names {
            let n = r.counts[b.index()];
            counts.set(b, n);
            percent.set(b, 100.0 * n as f64 / total);
        }
        let overall = r.overall.get();
        let last_free = self.robots.values().last().and_then(|x| x.first_free);
        let post = if last_free.is_some() {
            r.dissertation_post.get()
        } else {
            overall
        };
        let own = r.first_free.and_then(|_| r.own_post.get());
        let pick = |v: Option<(f64, f64)>, max: bool| {
            if interacting {
                v.map(|(a, b)| if max { b } else { a })
            } else {
                None
            }
        };
        RobotSummary {
            id,
            bsrt_counts: counts,
            bsrt_percent: percent,
            r_min: pick(overall, false),
            r_min_post: pick(post, false),
            r_max_post: pick(post, true),
            r_max: pick(overall, true),
            switches: r.switches,
            first_free_step: r.first_free,
            r_min_own_post: pick(own, false),
            r_max_own_post: pick(own, true),
            max_center_distance: r.max_center_distance,
            speed_commanded_max: r.max_commanded_v,
            speed_actual_max: r.max_step / self.dt_s,
            controller: String::new(),
            params: None,
        }
    }

    /// The swarm's cohesion summary.
    pub fn cohesion_summary(&self) -> CohesionSummary {
        let c = &self.cohesion;
        CohesionSummary {
            r_conv: self.r_conv,
            max_radius: c.max_radius,
            mean_radius: c.sum_radius / c.steps.max(1) as f64,
            final_radius: c.last_radius,
            fraction_within_r_conv: c.within as f64 / c.steps.max(1) as f64,
            first_step_within_r_conv: c.first_within,
            max_radius_after_first_within: c.first_within.map(|_| c.max_after_first_within),
            // The time to cohesion: none while the last step measured has a robot outside.
            stays_within_r_conv_from_step: if c.steps == 0 || c.last_radius > self.r_conv {
                None
            } else {
                c.last_outside.map_or(c.first_step, |out| Some(out + 1))
            },
            final_center: [c.last_center.x, c.last_center.y],
        }
    }
}

/// BSRT counts; behaviours the model does not have are left out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BsrtCounts {
    /// Repulsion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repulsion: Option<u64>,
    /// Attraction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attraction: Option<u64>,
    /// Convergence (pair).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<u64>,
    /// Free action.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free: Option<u64>,
}

impl BsrtCounts {
    fn set(&mut self, b: Behaviour, n: u64) {
        match b {
            Behaviour::Repulsion => self.repulsion = Some(n),
            Behaviour::Attraction => self.attraction = Some(n),
            Behaviour::Convergence => self.convergence = Some(n),
            Behaviour::Free => self.free = Some(n),
        }
    }
}

/// BSRT percentages of the run's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BsrtPercent {
    /// Repulsion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repulsion: Option<f64>,
    /// Attraction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attraction: Option<f64>,
    /// Convergence (pair).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<f64>,
    /// Free action.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free: Option<f64>,
}

impl BsrtPercent {
    fn set(&mut self, b: Behaviour, v: f64) {
        match b {
            Behaviour::Repulsion => self.repulsion = Some(v),
            Behaviour::Attraction => self.attraction = Some(v),
            Behaviour::Convergence => self.convergence = Some(v),
            Behaviour::Free => self.free = Some(v),
        }
    }
}

/// One robot's line of the run summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotSummary {
    /// Robot id, from 1.
    pub id: RobotId,
    /// BSRT counts.
    pub bsrt_counts: BsrtCounts,
    /// BSRT percentages.
    pub bsrt_percent: BsrtPercent,
    /// Overall minimum peer distance, metres.
    pub r_min: Option<f64>,
    /// The dissertation's "post-delay" minimum, computed as C.1 does (window of the last robot).
    pub r_min_post: Option<f64>,
    /// The dissertation's "post-delay" maximum.
    pub r_max_post: Option<f64>,
    /// Overall maximum peer distance, metres.
    pub r_max: Option<f64>,
    /// Behaviour switches.
    pub switches: u64,
    /// Step of the robot's own first free-action decision.
    pub first_free_step: Option<u64>,
    /// Minimum after the robot's *own* first free action (what Table 4.2 says it reports).
    pub r_min_own_post: Option<f64>,
    /// Maximum after the robot's own first free action.
    pub r_max_own_post: Option<f64>,
    /// Farthest distance from the swarm centre, metres.
    pub max_center_distance: f64,
    /// Largest linear speed the controller commanded, m/s (the dissertation's "excessive
    /// speeds" of the repulsive APF close to a peer, §5.1).
    pub speed_commanded_max: Option<f64>,
    /// Largest speed the robot moved at, m/s, measured from its poses (after `v_max`).
    pub speed_actual_max: f64,
    /// The law the robot steered by, by name: a built-in one, or its own program's (as its
    /// agent said it). Set by the run's summary.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub controller: String,
    /// The robot's own parameters, in a heterogeneous swarm (absent when all robots share the
    /// swarm's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<RobotParams>,
}

/// The gains and radii one robot stepped with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RobotParams {
    /// K1, K2, K3, `K_random`, `r_rep` and `r_att`.
    #[serde(flatten)]
    pub gains: crate::model::gains::Gains,
    /// The control law.
    pub controller: &'static str,
}

impl From<&crate::model::params::ModelParams> for RobotParams {
    fn from(p: &crate::model::params::ModelParams) -> Self {
        Self {
            gains: p.gains,
            controller: p.law.name(),
        }
    }
}

/// The swarm's cohesion summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CohesionSummary {
    /// `(M−1)/M · r_att`, metres.
    pub r_conv: f64,
    /// Largest swarm radius (farthest robot from the centre), metres.
    pub max_radius: f64,
    /// Mean swarm radius, metres.
    pub mean_radius: f64,
    /// Swarm radius at the last measured step, metres.
    pub final_radius: f64,
    /// Fraction of steps with every robot within `r_conv` of the centre.
    pub fraction_within_r_conv: f64,
    /// First step with every robot within `r_conv`.
    pub first_step_within_r_conv: Option<u64>,
    /// Largest radius from that step on.
    pub max_radius_after_first_within: Option<f64>,
    /// The time to cohesion: the first step from which every robot stays within `r_conv` to
    /// the end (`None` if the last step has a robot outside).
    pub stays_within_r_conv_from_step: Option<u64>,
    /// Swarm centre at the last measured step.
    pub final_center: [f64; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(x: f64, b: Behaviour, d: f64) -> Observation {
        Observation {
            commanded_v: None,
            pose: Pose {
                x,
                y: 0.0,
                theta: 0.0,
            },
            separation: Some(Separation {
                nearest: d,
                farthest: d,
            }),
            behaviour: b,
        }
    }

    #[test]
    fn counts_include_the_placeholder_and_not_the_last_decision() {
        let mut m = SwarmMetrics::new(1, 10.0, 0.01);
        m.observe(0, &[obs(0.0, Behaviour::Repulsion, 1.0)]);
        m.observe(1, &[obs(0.0, Behaviour::Attraction, 1.0)]);
        m.observe(2, &[obs(0.0, Behaviour::Attraction, 1.0)]);
        let c = m.robots()[RobotId::FIRST].counts();
        assert_eq!(c[Behaviour::Free.index()], 1);
        assert_eq!(c[Behaviour::Repulsion.index()], 1);
        assert_eq!(c[Behaviour::Attraction.index()], 1);
        assert_eq!(m.robots()[RobotId::FIRST].switches(), 1);
    }

    #[test]
    fn post_window_opens_after_the_last_robots_first_free_decision() {
        let mut m = SwarmMetrics::new(2, 10.0, 0.01);
        m.observe(
            0,
            &[
                obs(0.0, Behaviour::Repulsion, 1.0),
                obs(1.0, Behaviour::Repulsion, 1.0),
            ],
        );
        m.observe(
            1,
            &[
                obs(0.0, Behaviour::Free, 2.0),
                obs(2.0, Behaviour::Free, 2.0),
            ],
        );
        m.observe(
            2,
            &[
                obs(0.0, Behaviour::Free, 3.0),
                obs(3.0, Behaviour::Free, 3.0),
            ],
        );
        let s = m.robot_summary(
            RobotId::FIRST,
            &[Behaviour::Repulsion, Behaviour::Free],
            true,
        );
        assert_eq!((s.r_min, s.r_max), (Some(1.0), Some(3.0)));
        assert_eq!((s.r_min_post, s.r_max_post), (Some(3.0), Some(3.0)));
        assert_eq!(s.first_free_step, Some(1));
    }

    #[test]
    fn a_last_robot_never_free_makes_the_window_the_whole_run() {
        let mut m = SwarmMetrics::new(2, 10.0, 0.01);
        m.observe(
            0,
            &[
                obs(0.0, Behaviour::Free, 1.0),
                obs(1.0, Behaviour::Repulsion, 1.0),
            ],
        );
        m.observe(
            1,
            &[
                obs(0.0, Behaviour::Free, 2.0),
                obs(2.0, Behaviour::Repulsion, 2.0),
            ],
        );
        let s = m.robot_summary(
            RobotId::FIRST,
            &[Behaviour::Repulsion, Behaviour::Free],
            true,
        );
        assert_eq!((s.r_min_post, s.r_max_post), (Some(1.0), Some(2.0)));
        assert_eq!((s.r_min_own_post, s.r_max_own_post), (Some(2.0), Some(2.0)));
    }

    #[test]
    fn cohesion_measures_the_farthest_robot_from_the_centre() {
        let mut m = SwarmMetrics::new(2, 4.0, 0.01);
        m.observe(
            0,
            &[
                obs(-5.0, Behaviour::Free, 10.0),
                obs(5.0, Behaviour::Free, 10.0),
            ],
        );
        m.observe(
            1,
            &[
                obs(-1.0, Behaviour::Free, 2.0),
                obs(1.0, Behaviour::Free, 2.0),
            ],
        );
        let c = m.cohesion_summary();
        assert_eq!(c.max_radius, 5.0);
        assert_eq!(c.final_radius, 1.0);
        assert_eq!(c.first_step_within_r_conv, Some(1));
        assert_eq!(c.stays_within_r_conv_from_step, Some(1));
        // Out again, then in: the time to cohesion is the last return, not the first.
        let pair = |x: f64| {
            [
                obs(-x, Behaviour::Free, 2.0 * x),
                obs(x, Behaviour::Free, 2.0 * x),
            ]
        };
        m.observe(2, &pair(6.0));
        assert_eq!(m.cohesion_summary().stays_within_r_conv_from_step, None);
        m.observe(3, &pair(1.0));
        m.observe(4, &pair(2.0));
        let c = m.cohesion_summary();
        assert_eq!(c.first_step_within_r_conv, Some(1));
        assert_eq!(c.stays_within_r_conv_from_step, Some(3));
        assert_eq!(c.fraction_within_r_conv, 0.6);
    }
}
