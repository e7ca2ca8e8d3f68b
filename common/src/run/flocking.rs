//! The flocking metrics swarm researchers compare swarms by (`SwarmLab`; Vásárhelyi et al. 2018):
//! the order parameter (how aligned the velocities are), the polarisation of the headings,
//! collisions (pairs of robots of radius `robot_radius_m` that touch), the minimum separation,
//! and the connected components of the graph of robots within the link radius (`r_att`: the
//! distance up to which a robot is held by its peers), with the largest one's share of the
//! swarm. Measured at every step from the poses alone, in both backends.

use std::collections::HashSet;

use serde::Serialize;

use crate::model::id::RobotId;
use crate::model::potential::SeparationScan;
use crate::model::state::Pose;

/// The run's flocking metrics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FlockingSummary {
    /// Vásárhelyi et al.'s (2018) order parameter, the mean over the steps of the mean
    /// pairwise cosine of the moving robots' velocity directions (velocities from one step's
    /// displacement): 1 when every robot moves the same way, 0 on average when their
    /// directions are random, −1/(M−1) at worst. Steps with fewer than two moving robots do
    /// not count; `None` if none did.
    pub order_parameter_mean: Option<f64>,
    /// Its smallest value at one step.
    pub order_parameter_min: Option<f64>,
    /// Mean over the steps of the headings' polarisation `|Σ (cos θ_i, sin θ_i)| / N`: 1 when
    /// every heading is the same, about `1/√N` when they are random. (A robot that drives
    /// backwards heads against its velocity: the order parameter is the measure of motion.)
    pub polarisation_mean: f64,
    /// Its smallest value at one step.
    pub polarisation_min: f64,
    /// Contacts that began: a pair that came closer than two robot radii, at this step or on
    /// the way to it (the closest approach of their straight moves), and was not in contact at
    /// the step before.
    pub collisions: u64,
    /// The share of the robots in contact, mean over the steps (Vásárhelyi et al.'s collision
    /// ratio).
    pub contact_time_fraction: f64,
    /// The robot radius collisions are counted with, metres.
    pub robot_radius_m: f64,
    /// The smallest distance between two robots at any step, metres.
    pub min_separation: Option<f64>,
    /// The most connected components of the graph of pairs within `link_radius_m` at one step
    /// (1: one flock).
    pub components_max: usize,
    /// Their mean over the steps.
    pub components_mean: f64,
    /// Mean over the steps of the largest component's share of the robots (1: one flock).
    pub largest_cluster_fraction_mean: f64,
    /// Its smallest value at one step.
    pub largest_cluster_fraction_min: f64,
    /// The link radius of that graph, metres.
    pub link_radius_m: f64,
    /// The mean of the graph's algebraic connectivity λ₂ over the steps it was measured at
    /// (0 when split; it falls towards 0 before a split comes). Measured every
    /// [`crate::run::spectral::summary_stride`] steps, up to [`crate::run::spectral::SUMMARY_UP_TO`]
    /// robots; `None` if at no step.
    pub algebraic_connectivity_mean: Option<f64>,
    /// Its smallest value at one of those steps.
    pub algebraic_connectivity_min: Option<f64>,
    /// The steps λ₂ was measured at.
    pub algebraic_connectivity_steps: u64,
}

fn infinity() -> f64 {
    f64::INFINITY
}

fn lambda_bound() -> usize {
    crate::run::spectral::SUMMARY_UP_TO
}

/// The metrics so far.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct FlockingTrack {
    link: f64,
    radius: f64,
    steps: u64,
    /// Steps with two robots or more moving, and their order parameters' sum and minimum.
    order_steps: u64,
    order_sum: f64,
    order_min: f64,
    polar_sum: f64,
    polar_min: f64,
    largest_sum: f64,
    largest_min: f64,
    /// Each robot's position at the step before, by id (none before its first step).
    last: Vec<Option<(f64, f64)>>,
    /// The sum over the steps of the share of robots in contact.
    contact_sum: f64,
    collisions: u64,
    min_separation: Option<f64>,
    components_max: usize,
    components_sum: u64,
    touching: HashSet<(RobotId, RobotId)>,
    touching_now: HashSet<(RobotId, RobotId)>,
    /// The square of the farthest apart two robots can be now and have touched on the way
    /// (this step's).
    #[serde(skip)]
    sweep_sq: f64,
    #[serde(skip)]
    parent: Vec<usize>,
    /// The grid of [`Self::observe`] (kept to reuse the allocation).
    #[serde(skip)]
    grid: crate::model::grid::Grid,
    /// From how many robots on the pairs come from the grid.
    grid_from: usize,
    /// λ₂ at the steps it was measured at: how many, their sum and their minimum.
    #[serde(default)]
    lambda_steps: u64,
    #[serde(default)]
    lambda_sum: f64,
    #[serde(default = "infinity")]
    lambda_min: f64,
    /// The most robots λ₂ is measured for.
    #[serde(default = "lambda_bound")]
    lambda_up_to: usize,
    /// Whether this step measures λ₂, and its links (by index) so far.
    #[serde(skip)]
    lambda_now: bool,
    #[serde(skip)]
    links: Vec<(usize, usize)>,
    /// Each component's size by its root (kept to reuse the allocation).
    #[serde(skip)]
    sizes: Vec<usize>,
}

/// From how many robots on [`FlockingTrack::observe`] takes its pairs from a grid: below, every
/// pair costs less than sorting the cells.
pub const GRID_FROM: usize = 64;

impl FlockingTrack {
    /// Metrics with links up to `link_radius_m` and robots of radius `robot_radius_m`.
    pub fn new(link_radius_m: f64, robot_radius_m: f64) -> Self {
        Self {
            link: link_radius_m,
            radius: robot_radius_m,
            steps: 0,
            order_steps: 0,
            order_sum: 0.0,
            order_min: f64::INFINITY,
            polar_sum: 0.0,
            polar_min: f64::INFINITY,
            largest_sum: 0.0,
            largest_min: f64::INFINITY,
            last: Vec::new(),
            contact_sum: 0.0,
            collisions: 0,
            min_separation: None,
            components_max: 0,
            components_sum: 0,
            touching: HashSet::new(),
            touching_now: HashSet::new(),
            sweep_sq: f64::INFINITY,
            parent: Vec::new(),
            grid: crate::model::grid::Grid::default(),
            grid_from: GRID_FROM,
            sizes: Vec::new(),
            lambda_steps: 0,
            lambda_sum: 0.0,
            lambda_min: f64::INFINITY,
            lambda_now: false,
            links: Vec::new(),
            lambda_up_to: crate::run::spectral::SUMMARY_UP_TO,
        }
    }

    /// Measures λ₂ only for swarms of at most `robots` (a view that measures every frame
    /// cannot spend a summary's budget on it).
    #[must_use]
    pub fn with_lambda_up_to(mut self, robots: usize) -> Self {
        self.lambda_up_to = robots;
        self
    }

    /// Adds one step: the robots present and their poses, and `distance(i, j)` between the
    /// i-th and j-th of them (the distance between their positions, rounded as the caller
    /// must have it; it is asked for only near a threshold).
    ///
    /// Only pairs within the link or contact radius (or nearer than the smallest separation so
    /// far) change anything, so from [`GRID_FROM`] robots on the pairs come from a
    /// [`Grid`](crate::model::grid::Grid) of cells a little wider than that reach: each robot looks at
    /// the robots of its own cell and the eight around it, not at every robot (at 1,024 robots,
    /// 524,000 pairs a tick were the flocking thread's whole time, on the core the agents need).
    /// Every pair within the reach lies in neighbouring cells, so the metrics are the ones every
    /// pair gives, to the bit (a test compares them on random swarms). Only a step at which no
    /// pair is within the reach, while no pair ever was, looks at every pair, for the smallest
    /// separation alone.
    pub fn observe(&mut self, robots: &[(RobotId, Pose)], distance: impl Fn(usize, usize) -> f64) {
        let n = robots.len();
        if n == 0 {
            return;
        }
        self.begin(robots);
        let mut min = self.min_separation;
        let reach = self.link.max(2.0 * self.radius);
        if n >= self.grid_from && reach > 0.0 {
            self.observe_cells(robots, &distance, &mut min, reach);
            if min.is_none_or(|m| m > reach) {
                // The nearest pair is beyond every cell's neighbours: only a pass over every
                // pair finds it (it links nothing and touches nothing).
                min = self.min_separation;
                let mut bands = Bands::new(self.radius, self.link, min);
                for i in 0..n {
                    for j in i + 1..n {
                        if bands.may_be_nearer(square(robots, i, j)) {
                            let d = distance(i, j);
                            min = Some(min.map_or(d, |m: f64| m.min(d)));
                            bands.nearest(min);
                        }
                    }
                }
            }
        } else {
            let mut bands = Bands::new(self.radius, self.link, min);
            for i in 0..n {
                // Robot i's root, kept current across its pairs (half the lookups).
                let mut ri = root(&mut self.parent, i);
                for j in i + 1..n {
                    self.consider(robots, &distance, (&mut min, &mut bands), (i, &mut ri), j);
                }
            }
        }
        self.min_separation = min;
        self.finish(robots);
    }

    /// The pairs of [`Self::observe`] from a grid of cells wider than `reach`.
    fn observe_cells(
        &mut self,
        robots: &[(RobotId, Pose)],
        distance: &impl Fn(usize, usize) -> f64,
        min: &mut Option<f64>,
        reach: f64,
    ) {
        let mut grid = std::mem::take(&mut self.grid);
        grid.build_fine(reach, 2, robots.iter().map(|(_, p)| p.position()));
        let mut bands = Bands::new(self.radius, self.link, *min);
        // A robot's pairs come one after another: its root is found once for all of them
        // and kept current as they link, as in the pass over every pair.
        let mut current = (usize::MAX, 0);
        grid.for_each_pair(|i, j| {
            if current.0 != i {
                current = (i, root(&mut self.parent, i));
            }
            self.consider(robots, distance, (min, &mut bands), (i, &mut current.1), j);
        });
        self.grid = grid;
    }

    /// One pair of [`Self::observe`]: `distance` is the original's norm (libm `pow`), and the
    /// summary must be it to the bit; but most pairs are far from every threshold (the
    /// smallest separation so far, contact, the link radius), which the plain square tells
    /// apart ([`Bands`]). Only a pair whose square comes that close to one is measured.
    #[inline]
    fn consider(
        &mut self,
        robots: &[(RobotId, Pose)],
        distance: &impl Fn(usize, usize) -> f64,
        (min, bands): (&mut Option<f64>, &mut Bands),
        (i, ri): (usize, &mut usize),
        j: usize,
    ) {
        let q = square(robots, i, j);
        let (touching, linked) = if bands.is_close(q) {
            let d = distance(i, j);
            *min = Some(min.map_or(d, |m: f64| m.min(d)));
            bands.nearest(*min);
            (d < bands.touch, d <= bands.link)
        } else {
            (q < bands.touch_sq, q <= bands.link_sq)
        };
        // Most pairs of a cell's neighbours are neither.
        if touching || linked {
            self.pair(robots, (i, ri), j, (q, touching, linked));
        }
    }

    /// [`Self::observe`] with every distance at hand already: `distances[i * n + j]` between
    /// the i-th and the j-th of the `n` robots.
    pub fn observe_measured(&mut self, robots: &[(RobotId, Pose)], distances: &[f64]) {
        let n = robots.len();
        if n == 0 {
            return;
        }
        assert_eq!(distances.len(), n * n, "one distance per pair");
        self.begin(robots);
        let (touch, link) = (2.0 * self.radius, self.link);
        for i in 0..n {
            let row = &distances[i * n + i + 1..(i + 1) * n];
            if !row.is_empty() {
                // The smallest of a row as `f64::min` folds it: a scan four at a time, or, for
                // a row with nothing below infinity, the fold itself (a row of NaNs is NaN).
                let mut scan = SeparationScan::default();
                scan.add_all(row);
                let nearest = scan.finish().map_or_else(
                    || row.iter().copied().fold(f64::NAN, f64::min),
                    |s| s.nearest,
                );
                self.min_separation = Some(self.min_separation.map_or(nearest, |m| m.min(nearest)));
            }
            let mut ri = root(&mut self.parent, i);
            for (j, &d) in (i + 1..n).zip(row) {
                // Most pairs are neither: a comparison each.
                if d <= link || d < touch {
                    self.pair(robots, (i, &mut ri), j, (d * d, d < touch, d <= link));
                }
            }
        }
        self.finish(robots);
    }

    /// Starts a step: the order parameter and the polarisation, and no pair linked or
    /// touching yet.
    fn begin(&mut self, robots: &[(RobotId, Pose)]) {
        let (c, s) = robots.iter().fold((0.0, 0.0), |(c, s), (_, p)| {
            (c + p.theta.cos(), s + p.theta.sin())
        });
        let polar = c.hypot(s) / robots.len() as f64;
        self.polar_sum += polar;
        self.polar_min = self.polar_min.min(polar);
        if let Some(top) = robots.iter().map(|(id, _)| id.index()).max()
            && self.last.len() <= top
        {
            self.last.resize(top + 1, None);
        }
        let last = &self.last;
        let moved = robots.iter().filter_map(|&(id, p)| {
            let before = last[id.index()]?;
            Some((p.x - before.0, p.y - before.1))
        });
        // Two robots whose moves are at most D long came no nearer on the way than they are
        // now less 2D: a pair farther than two radii and 2D cannot have touched between the
        // steps (a NaN move is left out; it touches nothing).
        let longest = moved
            .clone()
            .map(|(dx, dy)| dx * dx + dy * dy)
            .fold(0.0, f64::max)
            .sqrt();
        let sweep = (2.0 * self.radius + 2.0 * longest) * (1.0 + 1e-6);
        self.sweep_sq = sweep * sweep;
        if let Some(order) = order_of(moved) {
            self.order_steps += 1;
            self.order_sum += order;
            self.order_min = self.order_min.min(order);
        }
        self.parent.clear();
        self.parent.extend(0..robots.len());
        self.touching_now.clear();
        let n = robots.len();
        self.lambda_now = (2..=self.lambda_up_to).contains(&n)
            && self
                .steps
                .is_multiple_of(crate::run::spectral::summary_stride(n));
        self.links.clear();
    }

    /// Records the pair of the i-th and j-th robots; `ri` is the i-th's root, kept current
    /// across its pairs (half the lookups).
    #[inline]
    fn pair(
        &mut self,
        robots: &[(RobotId, Pose)],
        (i, ri): (usize, &mut usize),
        j: usize,
        (sq, touching, linked): (f64, bool, bool),
    ) {
        // A contact between two steps: the two moved along straight segments, and their
        // closest approach on the way is what touched (a fast pass leaves no trace at either
        // end). Only pairs near at this step are looked at, which misses none while a step's
        // moves are shorter than half the link radius less a robot radius; and of those, only
        // the ones the longest move could have brought together.
        let touching =
            touching || (linked && sq <= self.sweep_sq && self.swept_touch(robots, i, j));
        if touching {
            // One key per pair, whichever way round it was met.
            let (a, b) = (robots[i].0, robots[j].0);
            self.touching_now.insert((a.min(b), a.max(b)));
        }
        if linked {
            if self.lambda_now {
                self.links.push((i, j));
            }
            let rj = root(&mut self.parent, j);
            if *ri != rj {
                self.parent[*ri] = rj;
                *ri = rj;
            }
        }
    }

    /// Whether the i-th and j-th robots came closer than two radii on their way from the last
    /// step's positions to these.
    fn swept_touch(&self, robots: &[(RobotId, Pose)], i: usize, j: usize) -> bool {
        let (a, b) = (robots[i], robots[j]);
        let (Some(Some(a0)), Some(Some(b0))) =
            (self.last.get(a.0.index()), self.last.get(b.0.index()))
        else {
            return false;
        };
        // r(t) = r0 + t·w, t in [0, 1]: the pair's offset on the way.
        let (r0x, r0y) = (b0.0 - a0.0, b0.1 - a0.1);
        let (wx, wy) = (
            (b.1.x - b0.0) - (a.1.x - a0.0),
            (b.1.y - b0.1) - (a.1.y - a0.1),
        );
        let ww = wx * wx + wy * wy;
        let t = if ww > 0.0 {
            (-(r0x * wx + r0y * wy) / ww).min(1.0)
        } else {
            0.0
        };
        if t <= 0.0 {
            // Closest where they started: the step before saw that.
            return false;
        }
        let (cx, cy) = (r0x + t * wx, r0y + t * wy);
        let touch = 2.0 * self.radius;
        cx * cx + cy * cy < touch * touch
    }

    /// Ends a step of the robots: contacts that began, the share in contact, the components,
    /// and each robot's position for the next step's velocities.
    fn finish(&mut self, robots: &[(RobotId, Pose)]) {
        let n = robots.len();
        for &(id, p) in robots {
            self.last[id.index()] = Some((p.x, p.y));
        }
        if !self.touching_now.is_empty() {
            let mut in_contact: Vec<RobotId> = self
                .touching_now
                .iter()
                .flat_map(|&(a, b)| [a, b])
                .collect();
            in_contact.sort_unstable();
            in_contact.dedup();
            self.contact_sum += in_contact.len() as f64 / n as f64;
        }
        self.collisions += self
            .touching_now
            .iter()
            .filter(|p| !self.touching.contains(p))
            .count() as u64;
        std::mem::swap(&mut self.touching, &mut self.touching_now);
        let components = (0..n).filter(|&i| root(&mut self.parent, i) == i).count();
        if self.lambda_now {
            let lambda = if components > 1 {
                0.0
            } else {
                crate::run::spectral::of_links(n, &self.links)
            };
            self.lambda_steps += 1;
            self.lambda_sum += lambda;
            self.lambda_min = self.lambda_min.min(lambda);
        }
        self.components_max = self.components_max.max(components);
        self.components_sum += components as u64;
        // The largest component: the most robots under one root, counted in one pass.
        let largest = if components == 1 {
            n
        } else {
            let mut size = std::mem::take(&mut self.sizes);
            size.clear();
            size.resize(n, 0);
            for i in 0..n {
                size[root(&mut self.parent, i)] += 1;
            }
            let largest = size.iter().copied().max().unwrap_or(0);
            self.sizes = size;
            largest
        };
        let share = largest as f64 / n as f64;
        self.largest_sum += share;
        self.largest_min = self.largest_min.min(share);
        self.steps += 1;
    }

    /// The summary, if any step was observed.
    pub fn summary(&self) -> Option<FlockingSummary> {
        (self.steps > 0).then(|| FlockingSummary {
            order_parameter_mean: (self.order_steps > 0)
                .then(|| self.order_sum / self.order_steps as f64),
            order_parameter_min: (self.order_steps > 0).then_some(self.order_min),
            polarisation_mean: self.polar_sum / self.steps as f64,
            polarisation_min: self.polar_min,
            largest_cluster_fraction_mean: self.largest_sum / self.steps as f64,
            largest_cluster_fraction_min: self.largest_min,
            collisions: self.collisions,
            contact_time_fraction: self.contact_sum / self.steps as f64,
            robot_radius_m: self.radius,
            min_separation: self.min_separation,
            components_max: self.components_max,
            components_mean: self.components_sum as f64 / self.steps as f64,
            link_radius_m: self.link,
            algebraic_connectivity_mean: (self.lambda_steps > 0)
                .then(|| self.lambda_sum / self.lambda_steps as f64),
            algebraic_connectivity_min: (self.lambda_steps > 0).then_some(self.lambda_min),
            algebraic_connectivity_steps: self.lambda_steps,
        })
    }
}

/// Vásárhelyi et al.'s order parameter of one step from the robots' displacements: the mean
/// over ordered pairs of moving robots of the cosine between their directions,
/// `(|Σ u_i|² − M) / (M (M − 1))` for the M unit directions `u_i` (the pairs' sum without
/// the pairs themselves). A robot that did not move has no direction. `None` below two.
pub fn order_of(displacements: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
    let (mut sx, mut sy, mut m) = (0.0, 0.0, 0u64);
    for (dx, dy) in displacements {
        let len = dx.hypot(dy);
        if len > 0.0 && len.is_finite() {
            sx += dx / len;
            sy += dy / len;
            m += 1;
        }
    }
    (m >= 2).then(|| {
        let m = m as f64;
        ((sx * sx + sy * sy - m) / (m * (m - 1.0))).clamp(-1.0, 1.0)
    })
}

/// The square of the offset between the i-th and j-th robots.
#[inline]
fn square(robots: &[(RobotId, Pose)], i: usize, j: usize) -> f64 {
    let (pi, pj) = (robots[i].1, robots[j].1);
    let (dx, dy) = (pj.x - pi.x, pj.y - pi.y);
    dx * dx + dy * dy
}

/// The squares of the offsets the thresholds lie at, and a band around each that a pair's
/// square must fall in to be measured: outside it the plain square, rounded a few parts in
/// 10^16 off the exact one, is on the same side of the threshold as the original's distance.
/// The bands are a part in 10^9 wide either side, far more than rounding moves a square.
#[derive(Clone, Copy, Debug)]
struct Bands {
    touch: f64,
    link: f64,
    touch_sq: f64,
    link_sq: f64,
    around_touch: (f64, f64),
    around_link: (f64, f64),
    /// Below this a pair may be nearer than the nearest so far (infinite before any).
    nearest_sq: f64,
}

impl Bands {
    fn new(radius: f64, link: f64, min: Option<f64>) -> Self {
        let touch = 2.0 * radius;
        let around = |t: f64| (t * t * (1.0 - 1e-9), t * t * (1.0 + 1e-9));
        let mut b = Self {
            touch,
            link,
            touch_sq: touch * touch,
            link_sq: link * link,
            around_touch: around(touch),
            around_link: around(link),
            nearest_sq: f64::INFINITY,
        };
        b.nearest(min);
        b
    }

    /// The smallest separation so far is `min`.
    #[inline]
    fn nearest(&mut self, min: Option<f64>) {
        self.nearest_sq = min.map_or(f64::INFINITY, |m| m * m * (1.0 + 1e-9));
    }

    /// Whether a pair of square `q` may be as near as the nearest so far, or nearer. A NaN
    /// may be: it is measured, as every pair was before a nearest one was known.
    #[inline]
    fn may_be_nearer(&self, q: f64) -> bool {
        q.partial_cmp(&self.nearest_sq) != Some(std::cmp::Ordering::Greater)
    }

    /// Whether a pair of square `q` must be measured.
    #[inline]
    fn is_close(&self, q: f64) -> bool {
        let within = |(lo, hi): (f64, f64)| q >= lo && q <= hi;
        self.may_be_nearer(q) || within(self.around_touch) || within(self.around_link)
    }
}

/// Union-find root with path halving.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

#[cfg(test)]
mod tests;
