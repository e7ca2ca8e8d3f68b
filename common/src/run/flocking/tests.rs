//! The flocking metrics against hand-made swarms and against every pair.
use super::*;

fn at(id: u32, x: f64, y: f64, theta: f64) -> (RobotId, Pose) {
    (RobotId::new(id).unwrap(), Pose { x, y, theta })
}

fn observe(t: &mut FlockingTrack, robots: &[(RobotId, Pose)]) {
    t.observe(robots, |i, j| {
        let (a, b) = (robots[i].1, robots[j].1);
        (a.x - b.x).hypot(a.y - b.y)
    });
}

#[test]
fn lambda_2_is_measured_every_stride_with_the_tracks_links() {
    // Five robots a metre apart on a line, linked to their neighbours: a path, whose λ₂
    // is 2 − 2 cos(π/5); then split in two.
    let line: Vec<_> = (1..=5).map(|i| at(i, f64::from(i), 0.0, 0.0)).collect();
    let mut t = FlockingTrack::new(1.0, 0.1);
    for _ in 0..150 {
        observe(&mut t, &line);
    }
    let s = t.summary().unwrap();
    let path = 2.0 - 2.0 * (std::f64::consts::PI / 5.0).cos();
    // Steps 0 and 100 of 150.
    assert_eq!(s.algebraic_connectivity_steps, 2);
    assert!((s.algebraic_connectivity_mean.unwrap() - path).abs() < 1e-12);
    let mut split = line.clone();
    split[4].1.x = 9.0;
    for _ in 0..100 {
        observe(&mut t, &split);
    }
    let s = t.summary().unwrap();
    assert_eq!(s.algebraic_connectivity_steps, 3);
    assert_eq!(s.algebraic_connectivity_min, Some(0.0));
    // A view that measures small swarms only.
    let mut small = FlockingTrack::new(1.0, 0.1).with_lambda_up_to(4);
    observe(&mut small, &line);
    assert_eq!(small.summary().unwrap().algebraic_connectivity_mean, None);
}

#[test]
fn pairs_told_apart_by_their_square_give_what_measuring_every_pair_gives() {
    // Pairs at the thresholds exactly and a hair either side, where only the measured
    // distance can decide, among pairs far from them.
    let (radius, link) = (0.5, 3.0);
    let mut robots = vec![at(1, 0.0, 0.0, 0.0)];
    let mut id = 1;
    for (k, d) in [1.0, link, 2.0 * radius, 7.0, 0.3].into_iter().enumerate() {
        for (e, eps) in [-1e-15_f64, 0.0, 1e-15].into_iter().enumerate() {
            id += 1;
            let a = 0.37 * f64::from(id);
            let r = d * (1.0 + eps);
            let (bx, by) = (40.0 * k as f64, 17.0 * e as f64);
            robots.push(at(id, bx, by, 0.0));
            id += 1;
            robots.push(at(id, bx + r * a.cos(), by + r * a.sin(), 0.0));
        }
    }
    // A measured distance that differs from the plain one in the last bits, as libm's
    // `pow` may.
    let measured = |i: usize, j: usize| {
        let (a, b) = (robots[i].1, robots[j].1);
        (b.x - a.x).hypot(b.y - a.y) * (1.0 + 2.0 * f64::EPSILON)
    };
    let mut t = FlockingTrack::new(link, radius);
    t.observe(&robots, measured);
    let s = t.summary().unwrap();
    let n = robots.len();
    let (mut min, mut touching, mut parent) = (f64::INFINITY, 0, (0..n).collect::<Vec<_>>());
    for i in 0..n {
        for j in i + 1..n {
            let d = measured(i, j);
            min = min.min(d);
            touching += usize::from(d < 2.0 * radius);
            if d <= link {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    let components = (0..n).filter(|&i| root(&mut parent, i) == i).count();
    assert_eq!(s.min_separation, Some(min));
    assert_eq!(s.collisions, touching as u64);
    assert_eq!(s.components_max, components);
    // The same step from a matrix of every distance, as the in-process simulator has it.
    let matrix: Vec<f64> = (0..n * n).map(|k| measured(k / n, k % n)).collect();
    let mut from_matrix = FlockingTrack::new(link, radius);
    from_matrix.observe_measured(&robots, &matrix);
    assert_eq!(from_matrix.summary(), Some(s));
}

#[test]
fn a_row_of_nan_distances_has_the_minimum_f64_min_gives() {
    let robots = [
        at(1, 0.0, 0.0, 0.0),
        at(2, 1.0, 0.0, 0.0),
        at(3, 2.0, 0.0, 0.0),
    ];
    let nan = f64::NAN;
    let mut t = FlockingTrack::new(10.0, 0.1);
    t.observe_measured(&robots, &[0.0, nan, nan, nan, 0.0, 3.0, nan, 3.0, 0.0]);
    assert_eq!(t.summary().unwrap().min_separation, Some(3.0));
    let mut t = FlockingTrack::new(10.0, 0.1);
    t.observe_measured(&robots[..2], &[0.0, nan, nan, 0.0]);
    assert!(t.summary().unwrap().min_separation.unwrap().is_nan());
}

#[test]
fn aligned_headings_order_one_and_two_groups_are_two_components() {
    let mut t = FlockingTrack::new(10.0, 0.5);
    observe(
        &mut t,
        &[
            at(1, 0.0, 0.0, 1.0),
            at(2, 5.0, 0.0, 1.0),
            at(3, 100.0, 0.0, 1.0),
        ],
    );
    let s = t.summary().unwrap();
    assert!((s.polarisation_mean - 1.0).abs() < 1e-12);
    assert_eq!(s.order_parameter_mean, None, "nobody has moved yet");
    assert_eq!(s.components_max, 2);
    assert!((s.largest_cluster_fraction_min - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(s.min_separation, Some(5.0));
    assert_eq!(s.collisions, 0);
}

#[test]
fn issue_24_the_order_parameter_is_of_velocities_not_headings() {
    // Two robots that head the same way but one drives backwards: polarised, not ordered.
    let mut t = FlockingTrack::new(100.0, 0.5);
    for k in 0..5 {
        let x = f64::from(k);
        observe(&mut t, &[at(1, x, 0.0, 0.0), at(2, -x, 10.0, 0.0)]);
    }
    let s = t.summary().unwrap();
    assert!((s.polarisation_mean - 1.0).abs() < 1e-12);
    assert_eq!(s.order_parameter_mean, Some(-1.0));
    // Three moving one way and one still: the still one has no direction.
    let mut t = FlockingTrack::new(100.0, 0.5);
    for k in 0..3 {
        let x = f64::from(k);
        let theta = f64::from(k); // headings that say nothing of the motion
        let robots = [
            at(1, x, 0.0, theta),
            at(2, x, 5.0, -theta),
            at(3, x, 10.0, 2.0 * theta),
            at(4, 50.0, 0.0, 0.0),
        ];
        observe(&mut t, &robots);
    }
    assert_eq!(t.summary().unwrap().order_parameter_min, Some(1.0));
    // The pairwise form, measured pair by pair.
    let dirs = [(1.0, 0.0), (0.0, 2.0), (-3.0, 0.1)];
    let unit = |(x, y): (f64, f64)| (x / x.hypot(y), y / x.hypot(y));
    let mut sum = 0.0;
    for (i, a) in dirs.iter().enumerate() {
        for (j, b) in dirs.iter().enumerate() {
            if i != j {
                let (a, b) = (unit(*a), unit(*b));
                sum += a.0 * b.0 + a.1 * b.1;
            }
        }
    }
    let pairwise = sum / 6.0;
    assert!((order_of(dirs).unwrap() - pairwise).abs() < 1e-12);
    assert_eq!(
        order_of([(1.0, 0.0), (0.0, 0.0)]),
        None,
        "one mover is no order"
    );
}

#[test]
fn issue_24_a_pass_between_two_steps_is_a_contact() {
    let mut t = FlockingTrack::new(10.0, 0.5);
    observe(&mut t, &[at(1, -2.0, 0.0, 0.0), at(2, 2.0, 0.2, 0.0)]);
    observe(&mut t, &[at(1, 2.0, 0.0, 0.0), at(2, -2.0, 0.2, 0.0)]);
    let s = t.summary().unwrap();
    assert_eq!(s.collisions, 1, "4 m apart at both steps, 0.2 m on the way");
    assert!((s.contact_time_fraction - 0.5).abs() < 1e-12);
    // Side by side the same way, 2 m apart all along: no contact.
    let mut t = FlockingTrack::new(10.0, 0.5);
    observe(&mut t, &[at(1, -2.0, 0.0, 0.0), at(2, -2.0, 2.0, 0.0)]);
    observe(&mut t, &[at(1, 2.0, 0.0, 0.0), at(2, 2.0, 2.0, 0.0)]);
    assert_eq!(t.summary().unwrap().collisions, 0);
}

#[test]
fn a_contact_counts_once_while_it_lasts() {
    let mut t = FlockingTrack::new(10.0, 0.5);
    let opposite = std::f64::consts::PI;
    for _ in 0..3 {
        observe(&mut t, &[at(1, 0.0, 0.0, 0.0), at(2, 0.8, 0.0, opposite)]);
    }
    observe(&mut t, &[at(1, 0.0, 0.0, 0.0), at(2, 5.0, 0.0, opposite)]);
    observe(&mut t, &[at(1, 0.0, 0.0, 0.0), at(2, 0.5, 0.0, opposite)]);
    let s = t.summary().unwrap();
    assert_eq!(s.collisions, 2);
    assert!(s.polarisation_mean < 1e-12, "opposite headings cancel");
    assert_eq!(s.components_max, 1);
}

#[test]
fn issue_20_the_grid_gives_what_every_pair_gives() {
    // Random swarms spread like a flock (a few peers within the link radius), some pairs
    // on a threshold to the bit, moving over steps that merge and split them, contacts
    // included; once the smallest separation is within reach, the grid takes over.
    let mut x = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for (n, side) in [(64, 150.0), (300, 300.0), (500, 900.0)] {
        let (link, radius) = (23.5, 0.5);
        let mut robots: Vec<(RobotId, Pose)> = (0..n)
            .map(|i| {
                let id = u32::try_from(i + 1).unwrap();
                at(id, side * uniform(), side * uniform(), 6.0 * uniform())
            })
            .collect();
        // Pairs exactly at the link radius, at contact, and one ulp inside each.
        for (k, d) in [link, 2.0 * radius, link * (1.0 - f64::EPSILON)]
            .into_iter()
            .enumerate()
        {
            let a = robots[k].1;
            robots[k + 10].1 = Pose { x: a.x + d, ..a };
        }
        let mut grid = FlockingTrack::new(link, radius);
        let mut every = FlockingTrack::new(link, radius);
        every.grid_from = usize::MAX;
        for _ in 0..12 {
            observe(&mut grid, &robots);
            observe(&mut every, &robots);
            for (_, p) in &mut robots[20..] {
                p.x += 8.0 * (uniform() - 0.5);
                p.y += 8.0 * (uniform() - 0.5);
            }
        }
        assert!(grid.summary().unwrap().min_separation.unwrap() < link);
        assert_eq!(grid.summary(), every.summary(), "{n} robots");
        assert!(
            grid.summary().unwrap().components_max > 1,
            "{n}: one flock only"
        );
    }
}

#[test]
fn issue_25_a_swarm_with_no_pair_within_reach_still_finds_its_nearest_pair() {
    // 100 robots on a 30 km square: no pair within the link radius, so the grid finds none
    // and the nearest pair is found over every pair; then two close in and the grid does.
    let mut robots: Vec<(RobotId, Pose)> = (0..100u32)
        .map(|i| {
            let (a, b) = (f64::from(i * 7919 % 100), f64::from(i * 104_729 % 97));
            at(i + 1, 300.0 * a + 0.37 * b, 309.0 * b + 0.11 * a, 0.0)
        })
        .collect();
    let (link, radius) = (23.5, 0.5);
    let mut grid = FlockingTrack::new(link, radius);
    let mut every = FlockingTrack::new(link, radius);
    every.grid_from = usize::MAX;
    observe(&mut grid, &robots);
    observe(&mut every, &robots);
    assert!(grid.summary().unwrap().min_separation.unwrap() > link);
    assert_eq!(grid.summary(), every.summary());
    robots[1].1 = Pose {
        x: robots[0].1.x + 3.0,
        ..robots[0].1
    };
    observe(&mut grid, &robots);
    observe(&mut every, &robots);
    assert_eq!(grid.summary().unwrap().min_separation, Some(3.0));
    assert_eq!(grid.summary(), every.summary());
}
