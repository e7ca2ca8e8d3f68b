//! Where `--robots N` puts a swarm of N: the layouts of the flock and the APF starts.

use std::f64::consts::PI;

use super::InitialPose;

/// `count` robots on a sunflower (Vogel's spiral: robot k at radius `c·√(k + ½)`, turned by the
/// golden angle from the one before), headings turned by the golden angle too. With
/// `c = 0.6 · spacing_m` every robot's nearest neighbour is 0.93 to 1.09 `spacing_m` away, whatever
/// the count: with the spacing in the middle of the free-action band, a flock of any size
/// starts with every robot free, none stacked in repulsion and no symmetry that holds it
/// still (a ring at the dissertation's `√200 m` put every robot of 16 inside `r_rep = 15`).
pub fn sunflower_layout(count: usize, spacing_m: f64) -> Vec<InitialPose> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let c = 0.6 * spacing_m;
    (0..count)
        .map(|k| {
            let (r, a) = (c * (k as f64 + 0.5).sqrt(), golden * k as f64);
            InitialPose::at(
                r * a.cos(),
                r * a.sin(),
                (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI,
            )
        })
        .collect()
}

/// `count` robots on a ring with neighbours `spacing_m` apart, robot 1 at north, the others
/// clockwise, heading 0 (the dissertation's four-robot start for `count = 4`, `spacing_m = √200`).
pub fn ring_layout(count: usize, spacing_m: f64) -> Vec<InitialPose> {
    if count == 1 {
        return vec![InitialPose::at(0.0, 0.0, 0.0)];
    }
    let n = count as f64;
    let radius = spacing_m / (2.0 * (std::f64::consts::PI / n).sin());
    (0..count)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 - 2.0 * std::f64::consts::PI * i as f64 / n;
            InitialPose::at(radius * a.cos(), radius * a.sin(), 0.0)
        })
        .collect()
}

/// The eight starts of codes B.1/B.2, written as the listings write them: exact zeros and
/// `R*cos(45*(pi/180))` for the diagonals.
pub(crate) fn dissertation_star(radius: f64) -> Vec<InitialPose> {
    let d = |deg: f64| {
        (
            radius * (deg * (PI / 180.0)).cos(),
            radius * (deg * (PI / 180.0)).sin(),
        )
    };
    let (c45, s45) = d(45.0);
    let (c135, s135) = d(135.0);
    let (c225, s225) = d(225.0);
    let (c315, s315) = d(315.0);
    xy_poses(&[
        (radius, 0.0),
        (c45, s45),
        (0.0, radius),
        (c135, s135),
        (-radius, 0.0),
        (c225, s225),
        (0.0, -radius),
        (c315, s315),
    ])
}

/// `count` starts evenly spread on a circle of `radius` about the origin, the first on +x
/// (the dissertation's eight when `count = 8`).
pub fn circle_starts(count: usize, radius: f64) -> Vec<InitialPose> {
    if count == 8 {
        return dissertation_star(radius);
    }
    (0..count)
        .map(|i| {
            let deg = 360.0 * i as f64 / count as f64;
            let a = deg * (PI / 180.0);
            InitialPose::at(radius * a.cos(), radius * a.sin(), 0.0)
        })
        .collect()
}

fn xy_poses(xy: &[(f64, f64)]) -> Vec<InitialPose> {
    xy.iter()
        .map(|&(x, y)| InitialPose::at(x, y, 0.0))
        .collect()
}
