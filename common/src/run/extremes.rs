//! Every robot's nearest and farthest peer at once, as [`Separation::scan`] over all the others
//! gives them, to the bit, without measuring every pair: the nearest from a sweep along the
//! swarm's wider axis, the farthest among the points of the swarm's convex hull. A report or a
//! monitor of 4,096 robots measured 16.8 million pairs a step for this.
//!
//! Both are exact, not approximations. The nearest: a sweep stops only once the gap along its
//! axis alone exceeds the best distance found, and every later point is farther along it. The
//! farthest: a convex function's maximum over a set is taken at a vertex of its hull, and the
//! hull kept here holds every point that is not inside it by a clear margin (a millionth of a
//! millionth of the swarm's size), so a point left out is strictly nearer than a kept one, in
//! floating point as in exact arithmetic.

use crate::model::geometry::{Position, distance};
use crate::model::potential::{Separation, SeparationScan};

/// Below this many points every pair is measured: the sweep and the hull cost more than they
/// save.
const PAIRS_BELOW: usize = 48;

/// The nearest and farthest of the other points from each point, in their order (`None` for a
/// point with no other).
pub fn separations(points: &[Position]) -> Vec<Option<Separation>> {
    let n = points.len();
    if n < PAIRS_BELOW {
        return every_pair(points);
    }
    let nearest = nearest(points);
    let hull = hull(points);
    (0..n)
        .map(|i| {
            let mut far = SeparationScan::default();
            for &j in hull.iter().filter(|&&j| j != i) {
                far.add(distance(points[i], points[j]));
            }
            let far = far.finish()?;
            Some(Separation {
                nearest: nearest[i],
                farthest: far.farthest,
            })
        })
        .collect()
}

/// [`separations`] by measuring every pair: what the shortcuts must give.
fn every_pair(points: &[Position]) -> Vec<Option<Separation>> {
    (0..points.len())
        .map(|i| {
            Separation::scan(
                points[i],
                points
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, p)| *p),
            )
        })
        .collect()
}

/// Each point's distance to its nearest other, by a sweep along the wider axis.
fn nearest(points: &[Position]) -> Vec<f64> {
    let spread = |f: fn(&Position) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        hi - lo
    };
    let along: fn(&Position) -> f64 = if spread(|p| p.x) >= spread(|p| p.y) {
        |p| p.x
    } else {
        |p| p.y
    };
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| along(&points[a]).total_cmp(&along(&points[b])));
    let mut out = vec![f64::INFINITY; points.len()];
    for (k, &i) in order.iter().enumerate() {
        let me = points[i];
        // As `SeparationScan::add` keeps it.
        let mut best = f64::INFINITY;
        // The gap along the axis never exceeds the distance; a margin far above rounding keeps
        // a pair whose two are equally far from being cut off by an ulp.
        let beyond = |gap: f64, best: f64| gap > best * (1.0 + 1e-9);
        for &j in &order[k + 1..] {
            if beyond(along(&points[j]) - along(&me), best) {
                break;
            }
            let d = distance(me, points[j]);
            best = if d < best { d } else { best };
        }
        for &j in order[..k].iter().rev() {
            if beyond(along(&me) - along(&points[j]), best) {
                break;
            }
            let d = distance(me, points[j]);
            best = if d < best { d } else { best };
        }
        out[i] = best;
    }
    out
}

/// The indices of the points on or near the convex hull (Andrew's monotone chain, keeping
/// every point that does not turn clearly inwards).
fn hull(points: &[Position]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        let (p, q) = (points[a], points[b]);
        p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y))
    });
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        lo = lo.min(p.x).min(p.y);
        hi = hi.max(p.x).max(p.y);
    }
    let size = hi - lo;
    // Whether `b` is inside the segment from `a` to `c` by more than a millionth of a
    // millionth of the swarm's size (|cross| / |c − a| is b's distance from the line, and
    // |c − a| is at most its L1 length).
    let inside = |a: Position, b: Position, c: Position| {
        let cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        cross < -1e-12 * size * ((c.x - a.x).abs() + (c.y - a.y).abs())
    };
    let mut kept = vec![false; points.len()];
    for pass in [
        &order[..],
        &order.iter().rev().copied().collect::<Vec<_>>()[..],
    ] {
        let mut chain: Vec<usize> = Vec::new();
        for &i in pass {
            while let [.., a, b] = chain[..]
                && inside(points[a], points[b], points[i])
            {
                chain.pop();
            }
            chain.push(i);
        }
        for i in chain {
            kept[i] = true;
        }
    }
    (0..points.len()).filter(|&i| kept[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small generator of its own: the test needs spread-out numbers, not a model stream.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn issue_21_the_sweep_and_the_hull_give_what_every_pair_gives_to_the_bit() {
        let mut rng = Lcg(7);
        let mut cases: Vec<Vec<Position>> = Vec::new();
        for n in [48usize, 64, 200, 1000] {
            // Scattered, clustered far from the origin, on a lattice (ties everywhere), on a
            // line (every point on the hull), and with robots on top of each other.
            cases.push(
                (0..n)
                    .map(|_| Position::new(rng.next() * 500.0, rng.next() * 80.0))
                    .collect(),
            );
            cases.push(
                (0..n)
                    .map(|_| Position::new(1e6 + rng.next(), -1e6 + rng.next() * 3.0))
                    .collect(),
            );
            let side = n.isqrt() + 1;
            cases.push(
                (0..n)
                    .map(|i| Position::new((i % side) as f64 * 2.5, (i / side) as f64 * 2.5))
                    .collect(),
            );
            cases.push(
                (0..n)
                    .map(|i| Position::new(0.1 * i as f64, 0.3 * i as f64))
                    .collect(),
            );
            cases.push(
                (0..n)
                    .map(|i| Position::new((i / 3) as f64, (i / 3) as f64 * 0.5))
                    .collect(),
            );
            // A circle: every point a hull vertex, the farthest nearly tied.
            cases.push(
                (0..n)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / n as f64;
                        Position::new(30.0 * a.cos(), 30.0 * a.sin())
                    })
                    .collect(),
            );
        }
        for (k, points) in cases.iter().enumerate() {
            let want = every_pair(points);
            let got = separations(points);
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                let bits =
                    |s: &Option<Separation>| s.map(|s| (s.nearest.to_bits(), s.farthest.to_bits()));
                assert_eq!(bits(g), bits(w), "case {k}, point {i} of {}", points.len());
            }
        }
    }

    #[test]
    fn one_point_has_no_separation_and_two_see_each_other() {
        assert_eq!(separations(&[Position::origin()]), vec![None]);
        let two = separations(&[Position::origin(), Position::new(3.0, 4.0)]);
        assert!(
            two.iter()
                .all(|s| s.is_some_and(|s| s.nearest == 5.0 && s.farthest == 5.0))
        );
    }
}
