//! The algebraic connectivity λ₂ of a swarm's proximity graph (Fiedler 1973): the second
//! smallest eigenvalue of the graph Laplacian `L = D − A`, where robots are linked when they
//! are within a link radius. λ₂ is 0 exactly when the graph is split, and it grows with how
//! well connected the graph is: a path of n robots has `2 − 2 cos(π/n)`, a complete graph n.
//! The connected-component count only sees a break once it has happened; a λ₂ falling towards 0
//! warns of one before it comes, which is why flocking papers (Olfati-Saber 2006) plot it.
//!
//! The eigenvalues come from nalgebra's symmetric eigen-decomposition of the dense Laplacian:
//! O(n³) time and O(n²) memory, so [`LAMBDA2_UP_TO`] bounds the swarms it is computed for.

use nalgebra::DMatrix;

/// The largest swarm λ₂ is computed for: a dense 1,024 × 1,024 Laplacian is 8 MiB and about a
/// second of eigen-decomposition; beyond it the answer is `None`.
pub const LAMBDA2_UP_TO: usize = 1024;

/// λ₂ of the graph of `points` linked when at most `link` apart (inclusive, as the flocking
/// metrics count a link). `None` below two points, above [`LAMBDA2_UP_TO`], or when a position
/// is not finite. A split graph gives exactly 0 (its components are found first, and rounding
/// would otherwise give a tiny value of either sign).
pub fn algebraic_connectivity(points: &[(f64, f64)], link: f64) -> Option<f64> {
    let n = points.len();
    if !(2..=LAMBDA2_UP_TO).contains(&n)
        || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
    {
        return None;
    }
    let link_sq = link * link;
    let mut links = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let (dx, dy) = (points[i].0 - points[j].0, points[i].1 - points[j].1);
            if dx * dx + dy * dy <= link_sq {
                links.push((i, j));
            }
        }
    }
    Some(of_links(n, &links))
}

/// λ₂ of the graph of `n` vertices and the undirected `links` between them (a link given twice
/// counts once). 0 for a split graph, found before any eigenvalue is computed.
pub fn of_links(n: usize, links: &[(usize, usize)]) -> f64 {
    if n < 2 {
        return 0.0;
    }
    let mut parent: Vec<usize> = (0..n).collect();
    for &(i, j) in links {
        let (a, b) = (root(&mut parent, i), root(&mut parent, j));
        parent[a.max(b)] = a.min(b);
    }
    if (0..n).any(|i| root(&mut parent, i) != 0) {
        return 0.0;
    }
    let mut laplacian = DMatrix::<f64>::zeros(n, n);
    for &(i, j) in links {
        if i != j && laplacian[(i, j)] == 0.0 {
            laplacian[(i, j)] = -1.0;
            laplacian[(j, i)] = -1.0;
            laplacian[(i, i)] += 1.0;
            laplacian[(j, j)] += 1.0;
        }
    }
    let mut values: Vec<f64> = laplacian.symmetric_eigenvalues().iter().copied().collect();
    values.sort_by(f64::total_cmp);
    // A connected graph's λ₂ is positive; rounding cannot take it below 0 by more than it is.
    values[1].max(0.0)
}

/// The largest swarm whose run summary measures λ₂ (a 512-robot decomposition takes about
/// 60 ms).
pub const SUMMARY_UP_TO: usize = 512;

/// Every how many observed steps the run summary measures λ₂ of `n` robots: the
/// decomposition's O(n³) spread over steps that cost O(n) to O(n²), so that it adds about 2% at
/// 4 and 64 robots and less above (100 steps is a second at T = 0.01 s).
pub fn summary_stride(n: usize) -> u64 {
    (n as u64 * n as u64 / 16).max(100)
}

fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// `n` points a metre apart on a line.
    fn line(n: usize) -> Vec<(f64, f64)> {
        (0..n).map(|i| (i as f64, 0.0)).collect()
    }

    #[test]
    fn a_path_has_two_minus_two_cos_pi_over_n() {
        for n in [2, 3, 5, 10, 40] {
            let got = algebraic_connectivity(&line(n), 1.0).unwrap();
            let want = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
            assert!(close(got, want), "n = {n}: {got} against {want}");
        }
    }

    #[test]
    fn a_ring_has_two_minus_two_cos_two_pi_over_n() {
        for n in [5_usize, 8, 12] {
            // On a circle whose chord between neighbours is 1: only neighbours are linked.
            let r = 0.5 / (std::f64::consts::PI / n as f64).sin();
            let ring: Vec<(f64, f64)> = (0..n)
                .map(|k: usize| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    (r * a.cos(), r * a.sin())
                })
                .collect();
            let got = algebraic_connectivity(&ring, 1.0 + 1e-9).unwrap();
            let want = 2.0 - 2.0 * (2.0 * std::f64::consts::PI / n as f64).cos();
            assert!(close(got, want), "n = {n}: {got} against {want}");
        }
    }

    #[test]
    fn a_complete_graph_has_n() {
        for n in [2, 4, 9] {
            let got = algebraic_connectivity(&line(n), 100.0).unwrap();
            assert!(close(got, n as f64), "n = {n}: {got}");
        }
    }

    #[test]
    fn two_components_have_zero_and_a_star_has_one() {
        let mut two = line(4);
        two.extend(line(3).iter().map(|&(x, y)| (x + 10.0, y)));
        assert_eq!(algebraic_connectivity(&two, 1.0), Some(0.0));
        // A star of 5 leaves: eigenvalues 0, 1 (four times), 6.
        let mut star = vec![(0.0, 0.0)];
        star.extend((0..5).map(|k| {
            let a = 2.0 * std::f64::consts::PI * f64::from(k) / 5.0;
            (a.cos(), a.sin())
        }));
        let got = algebraic_connectivity(&star, 1.0 + 1e-9).unwrap();
        assert!(close(got, 1.0), "{got}");
    }

    #[test]
    fn links_given_twice_count_once() {
        let once = of_links(3, &[(0, 1), (1, 2)]);
        assert_eq!(of_links(3, &[(0, 1), (1, 0), (1, 2), (1, 2)]), once);
        assert!(close(once, 1.0), "{once}");
        assert_eq!(of_links(3, &[(0, 1)]), 0.0);
        assert_eq!(summary_stride(4), 100);
        assert_eq!(summary_stride(256), 4096);
    }

    #[test]
    fn a_lone_robot_a_too_large_swarm_and_nan_have_none() {
        assert_eq!(algebraic_connectivity(&line(1), 1.0), None);
        assert_eq!(algebraic_connectivity(&line(LAMBDA2_UP_TO + 1), 1.0), None);
        assert_eq!(
            algebraic_connectivity(&[(0.0, 0.0), (f64::NAN, 0.0)], 1.0),
            None
        );
    }
}
