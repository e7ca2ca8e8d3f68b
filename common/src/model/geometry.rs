//! The model's geometry in nalgebra's types: a robot's position on the plane is a
//! [`Position`] (`Point2<f64>`, metres), a displacement a [`Displacement`] (`Vector2<f64>`).
//!
//! The types carry the geometry through the public API; the arithmetic on them stays the
//! original code's, coordinate by coordinate and in its order (squares through libm `pow`, see
//! [`crate::model::controller::sq`]), because nalgebra's norms round differently and every trajectory
//! must match the original to the last bit.

/// A point of the plane, metres.
pub type Position = nalgebra::Point2<f64>;

/// A displacement in the plane, metres.
pub type Displacement = nalgebra::Vector2<f64>;

/// The point `(x, y)`, metres.
pub fn position(x: f64, y: f64) -> Position {
    Position::new(x, y)
}

/// The distance from `from` to `to` as the original computes it: `sqrt((x_to − x_from)^2 +
/// (y_to − y_from)^2)` with `^` as libm `pow`.
pub fn distance(from: Position, to: Position) -> f64 {
    crate::model::controller::norm(to.x - from.x, to.y - from.y)
}

/// Whether [`distance`]`(from, to) <= r`, as that comparison finds, to the bit: the plain
/// square of the offset tells most pairs apart (rounding moves it by a few parts in 10^16, the
/// test leaves a margin of a part in 10^9); only one that close to the circle is measured.
#[inline]
pub fn within(from: Position, to: Position, r: f64) -> bool {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let (q, rr) = (dx * dx + dy * dy, r * r);
    // Far from under- and overflow, where the square is the square to those few parts.
    if rr.is_finite() && rr > 1e-290 {
        if q < rr * (1.0 - 1e-9) {
            return true;
        }
        if q > rr * (1.0 + 1e-9) {
            return false;
        }
    }
    distance(from, to) <= r
}

/// [`distance`] from `from` to each of `to`, into `out` (as long as `to`), to the bit.
///
/// The squares are taken in one branch-free pass that the compiler vectorizes; the few pairs
/// whose squares need `pow` (about one in twelve) are measured again one by one. A swarm of
/// N robots measures N(N−1)/2 pairs a step, so this is the simulator's inner loop.
pub fn distances_from(from: Position, to: &[Position], out: &mut [f64]) {
    use crate::model::controller::sq_fast;
    assert_eq!(to.len(), out.len(), "one distance per position");
    let mut slow = false;
    for (d, q) in out.iter_mut().zip(to) {
        let (hx, x_exact) = sq_fast(q.x - from.x);
        let (hy, y_exact) = sq_fast(q.y - from.y);
        let exact = x_exact & y_exact;
        *d = (hx + hy).sqrt();
        // A NaN marks the pair to measure again (a NaN distance is measured again, harmlessly).
        *d = if exact { *d } else { f64::NAN };
        slow |= !exact;
    }
    if slow {
        for (d, &q) in out.iter_mut().zip(to) {
            if d.is_nan() {
                *d = distance(from, q);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_25_within_is_the_comparison_of_the_distance() {
        let from = Position::new(1.25, -3.5);
        let mut rng = crate::model::rng::Mt19937::from_u32(25);
        let mut uniform = move || rng.next_f64();
        for _ in 0..20_000 {
            let r = 40.0 * uniform();
            let a = std::f64::consts::TAU * uniform();
            // On the circle, a hair either side, and anywhere near it.
            for scale in [1.0, 1.0 - 1e-15, 1.0 + 1e-15, 2.0 * uniform()] {
                let to = Position::new(from.x + r * scale * a.cos(), from.y + r * scale * a.sin());
                assert_eq!(within(from, to, r), distance(from, to) <= r, "{to:?} {r}");
            }
        }
        for (to, r) in [
            (Position::new(f64::NAN, 0.0), 1.0),
            (Position::new(f64::INFINITY, 0.0), 1.0),
            (Position::new(1e200, 0.0), 1e300),
            (Position::new(1.25 + 1e-170, -3.5), 1e-160),
            (Position::new(1.25, -3.5), 0.0),
        ] {
            assert_eq!(within(from, to, r), distance(from, to) <= r, "{to:?} {r}");
        }
    }

    #[test]
    fn distance_is_the_original_norm_not_nalgebras() {
        let (a, b) = (position(0.1, 0.2), position(-3.7, 11.3));
        assert_eq!(
            distance(a, b),
            crate::model::controller::norm(b.x - a.x, b.y - a.y)
        );
        assert!((distance(a, b) - nalgebra::distance(&a, &b)).abs() < 1e-12);
    }

    #[test]
    fn distances_in_a_batch_are_each_distance_to_the_bit() {
        // Coordinates on a fine grid, where many squares fall near a rounding midpoint and take
        // `pow`, with a NaN and an infinity among them.
        let mut to: Vec<Position> = (0..4_000)
            .map(|i| {
                let t = f64::from(i);
                position(t.mul_add(0.377, -700.0), (t * 0.613).sin() * 300.0)
            })
            .collect();
        to.extend([position(f64::NAN, 1.0), position(f64::INFINITY, 0.0)]);
        let from = position(3.479_226_211_016_481_3, -0.25);
        let mut out = vec![0.0; to.len()];
        distances_from(from, &to, &mut out);
        let mut slow = 0;
        for (&d, &q) in out.iter().zip(&to) {
            let one = distance(from, q);
            assert!(
                d.to_bits() == one.to_bits() || (d.is_nan() && one.is_nan()),
                "{q}"
            );
            slow += u32::from(!crate::model::controller::sq_fast(q.x - from.x).1);
        }
        assert!(slow > 50, "only {slow} squares took pow");
    }
}
