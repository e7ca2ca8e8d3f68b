//! The position tracking controller of Lee et al. (eq. 2.7 / 4.5) and the arithmetic it needs
//! to match the original code bit for bit.
//!
//! `r = ‖x − x_d‖`, `ψ = atan2(y − y_d, x − x_d)`, `φ = π + θ − ψ`, `v = K1 r cos φ`,
//! `ω = −K1 sin φ cos φ − K2 φ`. Angles are never wrapped, as in the original: θ accumulates.
//! Every expression is evaluated left to right as the MATLAB source writes it.

use std::f64::consts::PI;

/// MATLAB's `x^2`, which is the C library's `pow(x, 2)`.
///
/// glibc's `pow(x, 2)` differs from the correctly rounded `x * x` in about one case in 1,200,
/// and the original trajectories depend on it (ORACLE.md §5). LLVM rewrites `powf(2.0)` with a
/// constant exponent into a multiply, so the exponent is hidden from the optimizer.
#[inline]
pub fn sq(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// MATLAB's `x^3` (`pow(x, 3)`), kept opaque for the same reason as [`sq`].
#[inline]
pub fn cube(x: f64) -> f64 {
    x.powf(std::hint::black_box(3.0))
}

/// `sqrt(x^2 + y^2)` as the original writes it (not `hypot`, which rounds differently).
#[inline]
pub fn norm(x: f64, y: f64) -> f64 {
    (sq(x) + sq(y)).sqrt()
}

/// Linear and angular velocity commanded by the tracking controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Velocity {
    /// Linear velocity `v`, m/s.
    pub v: f64,
    /// Angular velocity `ω`, rad/s.
    pub omega: f64,
}

/// The controller for tracking vector `(ex, ey) = x − x_d` at heading `theta_rad`.
#[inline]
pub fn track(k1: f64, k2: f64, theta_rad: f64, ex: f64, ey: f64) -> Velocity {
    let r = norm(ex, ey);
    let psi = ey.atan2(ex);
    let phi = PI + theta_rad - psi;
    let v = k1 * r * phi.cos();
    let omega = -k1 * phi.sin() * phi.cos() - k2 * phi;
    Velocity { v, omega }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Integrates the closed loop toward a fixed goal with the old-heading Euler step.
    fn settle(x0: f64, y0: f64, th0: f64, steps: usize) -> (f64, f64) {
        let (mut x, mut y, mut th) = (x0, y0, th0);
        let dt = 0.001;
        for _ in 0..steps {
            let u = track(2.0, 10.0, th, x, y);
            x += u.v * th.cos() * dt;
            y += u.v * th.sin() * dt;
            th += u.omega * dt;
        }
        let r = norm(x, y);
        let psi = y.atan2(x);
        let phi = PI + th - psi;
        // φ is defined up to whole turns once θ accumulates; compare its wrapped value.
        let phi_wrapped = (phi + PI).rem_euclid(2.0 * PI) - PI;
        (r, phi_wrapped)
    }

    #[test]
    fn lemma_1_r_and_phi_go_to_zero_from_the_four_quadrants() {
        for &(x, y, th) in &[
            (10.0, 0.0, 0.0),
            (-5.0, 7.0, 2.0),
            (0.5, -9.0, -1.0),
            (-3.0, -3.0, 3.0),
        ] {
            let (r, phi) = settle(x, y, th, 20_000);
            assert!(r < 1e-3, "r = {r} from ({x}, {y}, {th})");
            assert!(phi.abs() < 1e-3, "phi = {phi} from ({x}, {y}, {th})");
        }
    }

    #[test]
    fn sq_is_libm_pow_not_a_multiply() {
        // The case ORACLE.md §5 gives: glibc pow(x, 2) is not the rounded product here.
        let x = -3.479_226_211_016_481_3_f64;
        assert_eq!(sq(x).to_bits(), x.powf(std::hint::black_box(2.0)).to_bits());
        assert_ne!(sq(x).to_bits(), (x * x).to_bits());
    }

    proptest! {
        #[test]
        fn controller_output_is_finite_for_finite_input(
            th in -1e3f64..1e3, ex in -1e4f64..1e4, ey in -1e4f64..1e4
        ) {
            let u = track(2.0, 10.0, th, ex, ey);
            prop_assert!(u.v.is_finite() && u.omega.is_finite());
        }

        #[test]
        fn facing_the_goal_drives_forward(ex in 0.1f64..100.0) {
            // Goal straight ahead on +x (robot at +ex relative... i.e. x - x_d = -ex): φ = 0.
            let u = track(2.0, 10.0, 0.0, -ex, 0.0);
            prop_assert!(u.v > 0.0);
            prop_assert!(u.omega.abs() < 1e-9);
        }
    }
}
