//! The model's geometry in nalgebra's types: a robot's position on the plane is a
//! [`Position`] (`Point2<f64>`, metres), a displacement a [`Displacement`] (`Vector2<f64>`).
//!
//! The types carry the geometry through the public API; the arithmetic on them stays the
//! original code's, coordinate by coordinate and in its order (squares through libm `pow`, see
//! [`crate::controller::sq`]), because nalgebra's norms round differently and every trajectory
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
    crate::controller::norm(to.x - from.x, to.y - from.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_the_original_norm_not_nalgebras() {
        let (a, b) = (position(0.1, 0.2), position(-3.7, 11.3));
        assert_eq!(
            distance(a, b),
            crate::controller::norm(b.x - a.x, b.y - a.y)
        );
        assert!((distance(a, b) - nalgebra::distance(&a, &b)).abs() < 1e-12);
    }
}
