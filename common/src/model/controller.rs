//! The position tracking controller of Lee et al. (eq. 2.7 / 4.5) and the arithmetic it needs
//! to match the original code bit for bit.
//!
//! `r = ‖x − x_d‖`, `ψ = atan2(y − y_d, x − x_d)`, `φ = π + θ − ψ`, `v = K1 r cos φ`,
//! `ω = −K1 sin φ cos φ − K2 φ`. Angles are never wrapped, as in the original: θ accumulates.
//! Every expression is evaluated left to right as the MATLAB source writes it.

use std::f64::consts::PI;

/// MATLAB's `x^2`, which is the C library's `pow(x, 2)`, to the bit, at the cost of a multiply
/// in 24 cases out of 25 (nine out of ten outside `[2^-20, 2^20]`).
///
/// glibc's `pow(x, 2)` differs from the correctly rounded `x * x` in about one case in 1,200,
/// and the original trajectories depend on it. But glibc's `pow` is within 0.52 ULP of the exact
/// result, so it can differ from `x * x` only when the exact square lies within 0.48 ULP of the
/// midpoint between two doubles. The exact rounding error of `x * x` is computed without FMA
/// (Dekker's product); when it is below 0.45 ULP, `pow` cannot return anything but `x * x`, and
/// `x * x` is the answer. Otherwise, and outside the range where the error is exact, `pow`
/// itself is called. A test compares the two over millions of values; the golden trajectories
/// check it end to end.
///
/// The 0.52 ULP is the worst case over every `x` and `y`; most of it is the error of `log x`
/// multiplied by `y log x`, up to 710 near overflow. For `y = 2` and `|x|` in `[2^-20, 2^20]`
/// (every coordinate difference the model meets), `|y log x| ≤ 28` leaves glibc's `exp` step
/// (within 0.509 ULP: 0.009 before its rounding) plus under 0.001 ULP. There `pow` can differ from
/// `x * x` only beyond 0.49 ULP, and the fast path goes up to 0.48: 4% of squares call `pow`
/// instead of 10%. Measured over 2·10⁸ random `x` in `[10^-6, 10^6]`: the 166,992 squares where
/// `pow` is not `x * x` all have a rounding error of at least 0.4916 ULP.
#[inline]
pub fn sq(x: f64) -> f64 {
    let (hi, exact) = sq_fast(x);
    if exact || far_square_is_exact(x, hi) {
        hi
    } else {
        libm_sq(x)
    }
}

/// `x * x` and whether it is what `pow(x, 2)` returns for `|x|` in `[2^-20, 2^20]` (an error
/// below 0.48 ULP), without a branch, so that a loop over many squares vectorizes
/// ([`crate::model::geometry::distances_from`]). `false` says only that this test cannot tell.
#[inline]
pub fn sq_fast(x: f64) -> (f64, bool) {
    let hi = x * x;
    let a = x.abs();
    let lo = square_rounding_error(a, hi);
    let binade = binade(hi);
    // `binade · 2^-52` is the spacing of doubles at `hi`. Where `hi` is a power of two the
    // spacing below is half, and the bound would not hold on that side: such squares go to
    // `pow`. A NaN fails every comparison.
    // `&`, not `&&`: a short circuit is a branch, and the loop would not vectorize.
    #[allow(clippy::needless_bitwise_bool, clippy::manual_range_contains)]
    let exact = (a >= 1.0 / 1_048_576.0)
        & (a <= 1_048_576.0)
        & (hi != binade)
        & (lo.abs() < binade * (0.48 / 4_503_599_627_370_496.0));
    (hi, exact)
}

/// Whether `hi = x * x` is `pow(x, 2)` for `|x|` outside `[2^-20, 2^20]`: an error below 0.45
/// ULP, where Dekker's product is exact and `hi` a normal double (`|x|` in `[1e-120, 1e120]`).
#[inline]
fn far_square_is_exact(x: f64, hi: f64) -> bool {
    let a = x.abs();
    error_is_known(a, hi)
        && square_rounding_error(a, hi).abs() < binade(hi) * (0.45 / 4_503_599_627_370_496.0)
}

/// Whether the rounding error of `hi = a * a` is known exactly (Dekker's product is exact for
/// `a` in `[1e-120, 1e120]`) and `hi` is no power of two, whose lower neighbour is half as far.
#[inline]
fn error_is_known(a: f64, hi: f64) -> bool {
    (1e-120..=1e120).contains(&a) && hi != binade(hi)
}

/// The power of two at or below `hi` (positive and normal): its exponent bits alone.
#[inline]
fn binade(hi: f64) -> f64 {
    f64::from_bits(hi.to_bits() & 0x7ff0_0000_0000_0000)
}

/// `pow(x, 2)` from the C library; LLVM rewrites `powf(2.0)` with a constant exponent into a
/// multiply, so the exponent is hidden from the optimizer.
#[inline]
pub fn libm_sq(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// `a·a − hi` for `a ≥ 0` and `hi = a * a` (Dekker's split product), exact for `a` in
/// `[2^-400, 2^400]`, far from overflow and underflow.
#[inline]
fn square_rounding_error(a: f64, hi: f64) -> f64 {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let c = SPLIT * a;
    let ah = c - (c - a);
    let al = a - ah;
    ((ah * ah - hi) + 2.0 * ah * al) + al * al
}

/// MATLAB's `x^3` (`pow(x, 3)`), kept opaque for the same reason as [`sq`].
#[inline]
pub fn cube(x: f64) -> f64 {
    x.powf(std::hint::black_box(3.0))
}

/// `sqrt(x^2 + y^2)` as the original writes it (not `hypot`, which rounds differently).
///
/// Where a square is in doubt ([`sq_fast`]), `pow(x, 2)` is `x * x` or its neighbour on the
/// side of the exact square: glibc's `pow` is within 0.54 ULP of the exact value, which is
/// within 0.5 ULP of `x * x`, and every other double is 1 ULP farther. When each choice gives
/// the same norm (the sum and the root round a one-ULP change of the smaller square away in
/// most cases), that norm is the original's and `pow` is not called.
#[inline]
pub fn norm(x: f64, y: f64) -> f64 {
    let (hx, x_exact) = sq_fast(x);
    let (hy, y_exact) = sq_fast(y);
    if x_exact && y_exact {
        return (hx + hy).sqrt();
    }
    if let (Some(cx), Some(cy)) = (pow_squares(x, hx, x_exact), pow_squares(y, hy, y_exact)) {
        let r = (cx[0] + cy[0]).sqrt();
        let agree = |a: f64, b: f64| (a + b).sqrt().to_bits() == r.to_bits();
        if agree(cx[0], cy[1]) && agree(cx[1], cy[0]) && agree(cx[1], cy[1]) {
            return r;
        }
    }
    (sq(x) + sq(y)).sqrt()
}

/// The doubles `pow(x, 2)` can be, for `hi = x * x` (one if `exact`), or `None` where that
/// cannot be told ([`error_is_known`]).
#[inline]
fn pow_squares(x: f64, hi: f64, exact: bool) -> Option<[f64; 2]> {
    if exact {
        return Some([hi, hi]);
    }
    let a = x.abs();
    if !error_is_known(a, hi) {
        return None;
    }
    let lo = square_rounding_error(a, hi);
    Some([
        hi,
        if lo > 0.0 {
            hi.next_up()
        } else {
            hi.next_down()
        },
    ])
}

/// Linear and angular velocity commanded by the tracking controller.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

    /// A small xorshift: the tests must not depend on the model's own RNG.
    fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    #[test]
    fn the_fast_square_is_libm_pow_to_the_bit() {
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let (mut fast, mut differs, mut band) = (0u32, 0u32, 0u32);
        for i in 0..4_000_000u32 {
            // Values across every scale the model meets (1e-9 m to 1e9 m), either sign, and the
            // raw bit patterns of arbitrary doubles.
            let r = next();
            let x = if i % 4 == 3 {
                f64::from_bits(r)
            } else {
                let mag = 10f64.powf((r >> 11) as f64 / (1u64 << 53) as f64 * 18.0 - 9.0);
                if r & 1 == 0 { mag } else { -mag }
            };
            let (a, b) = (sq(x), libm_sq(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "sq({x:e}) = {a:e}, pow = {b:e}"
            );
            fast += u32::from(sq_fast(x).1 || far_square_is_exact(x, x * x));
            differs += u32::from(b.is_finite() && b.to_bits() != (x * x).to_bits());
            // The squares the wider bound near 1 takes fast: an error between 0.45 and 0.48 ULP.
            if sq_fast(x).1 {
                let lo = square_rounding_error(x.abs(), x * x);
                let ulp = (x * x).next_up() - x * x;
                band += u32::from((0.45 * ulp..0.48 * ulp).contains(&lo.abs()));
            }
        }
        assert!(
            band > 10_000,
            "only {band} squares in the 0.45-0.48 ULP band"
        );
        assert!(fast > 2_000_000, "the fast path was taken {fast} times");
        // The cases that matter: where libm's pow is not x * x. There must be many, or the test
        // would pass without having met one.
        assert!(differs > 500, "pow and x * x differed only {differs} times");
        for x in [
            0.0,
            -0.0,
            1.0,
            2.0,
            0.5,
            f64::INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN_POSITIVE,
        ] {
            let (a, b) = (sq(x), libm_sq(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{x}"
            );
        }
    }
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
    fn the_norm_is_the_original_to_the_bit_and_rarely_asks_pow() {
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let value = |r: u64| {
            let mag = 10f64.powf((r >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 3.0);
            if r & 1 == 0 { mag } else { -mag }
        };
        let (mut doubtful, mut asked) = (0u32, 0u32);
        for _ in 0..2_000_000u32 {
            let (x, y) = (value(next()), value(next()));
            let original = (libm_sq(x) + libm_sq(y)).sqrt();
            assert_eq!(
                norm(x, y).to_bits(),
                original.to_bits(),
                "norm({x:e}, {y:e})"
            );
            if !(sq_fast(x).1 && sq_fast(y).1) {
                doubtful += 1;
                let (cx, cy) = (
                    pow_squares(x, x * x, sq_fast(x).1),
                    pow_squares(y, y * y, sq_fast(y).1),
                );
                let settled = cx.zip(cy).is_some_and(|(cx, cy)| {
                    let r = (cx[0] + cy[0]).sqrt().to_bits();
                    [(0, 1), (1, 0), (1, 1)]
                        .iter()
                        .all(|&(i, j)| (cx[i] + cy[j]).sqrt().to_bits() == r)
                });
                asked += u32::from(!settled);
            }
        }
        // Pairs in doubt must be met, and most of them settled without `pow`.
        assert!(doubtful > 50_000, "only {doubtful} pairs in doubt");
        assert!(asked < doubtful / 2, "pow asked for {asked} of {doubtful}");
        for (x, y) in [
            (0.0, 0.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, 2.0),
            (1e-300, 3.0),
            (4.0, 1e200),
        ] {
            let original = (libm_sq(x) + libm_sq(y)).sqrt();
            let n = norm(x, y);
            assert!(n.to_bits() == original.to_bits() || (n.is_nan() && original.is_nan()));
        }
    }

    #[test]
    fn sq_is_libm_pow_not_a_multiply() {
        // The case docs/ORIGINAL.md §5 gives: glibc pow(x, 2) is not the rounded product here.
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
