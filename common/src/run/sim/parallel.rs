//! The simulator's robots split among threads. Each part is a run of robots in id order, and
//! every robot's step reads only what the step before left (poses, distances, the grid), so
//! the split changes where a robot is stepped, never what it computes: the same bits on any
//! number of threads.
//!
//! The threads are a pool that lives as long as the simulation: a thread started and joined
//! per step cost some 70 µs of system time, twice a step, which at 256 robots was more than a
//! second thread saved.

use std::ops::Range;

/// Fewest robots a thread is given: below, handing it its part costs more than it saves.
pub const ROBOTS_PER_THREAD: usize = 64;

/// How many threads a step of `n` robots is worth, at most `threads`.
pub fn threads_for(n: usize, threads: usize) -> usize {
    threads.clamp(1, (n / ROBOTS_PER_THREAD).max(1))
}

/// `n` robots in `parts` runs of (nearly) one size.
pub fn even(n: usize, parts: usize) -> Vec<Range<usize>> {
    let parts = parts.clamp(1, n.max(1));
    (0..parts)
        .map(|p| n * p / parts..n * (p + 1) / parts)
        .collect()
}

/// The `n` rows of the upper triangle of a pair matrix (row i has `n − 1 − i` pairs) in
/// `parts` runs of about as many pairs each.
pub fn triangle(n: usize, parts: usize) -> Vec<Range<usize>> {
    if n == 0 {
        return std::iter::once(0..0).collect();
    }
    let parts = parts.clamp(1, n);
    let pairs = |rows: usize| rows * (2 * n - rows - 1) / 2; // pairs in rows 0..rows
    let total = pairs(n);
    let mut bounds = vec![0];
    let mut row = 0;
    for p in 1..parts {
        let target = total * p / parts;
        while row < n && pairs(row) < target {
            row += 1;
        }
        bounds.push(row);
    }
    bounds.push(n);
    bounds.windows(2).map(|w| w[0]..w[1]).collect()
}

/// `v` cut into the runs `ranges` (consecutive, from 0, covering `v` when it is as long as the
/// last one ends; an empty `v`, as the perceptions of a perfectly sensing swarm, gives empty
/// runs).
pub fn split<'a, T>(v: &'a mut [T], ranges: &[Range<usize>]) -> Vec<&'a mut [T]> {
    split_rows(v, ranges, 1)
}

/// [`split`] of a matrix of rows `width` long, the runs counting rows.
pub fn split_rows<'a, T>(
    mut v: &'a mut [T],
    ranges: &[Range<usize>],
    width: usize,
) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(ranges.len());
    for r in ranges {
        let len = (r.len() * width).min(v.len());
        let (part, rest) = v.split_at_mut(len);
        out.push(part);
        v = rest;
    }
    out
}

/// A pool of `threads − 1` threads that, with the caller's, run a step's parts; none for one
/// thread.
pub fn pool(threads: usize) -> Option<std::sync::Arc<rayon::ThreadPool>> {
    (threads > 1)
        .then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads - 1)
                .thread_name(|i| format!("swarm-sim-{}", i + 1))
                .build()
                .ok()
        })
        .flatten()
        .map(std::sync::Arc::new)
}

/// Runs `f` on every part, the last on the caller's thread and the others on `pool`'s, and
/// gives what each gave, in order. A panic in a part (a user's control law) reaches the
/// caller with its own message, once every part has ended.
pub fn run<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    parts: Vec<T>,
    f: impl Fn(T) -> R + Sync,
) -> Vec<R> {
    let Some(pool) = pool.filter(|_| parts.len() > 1) else {
        return parts.into_iter().map(f).collect();
    };
    let f = &f;
    let mut out: Vec<Option<R>> = std::iter::repeat_with(|| None).take(parts.len()).collect();
    pool.in_place_scope(|s| {
        let mut slots = out.iter_mut();
        let mut parts = parts.into_iter();
        let mine = parts.next_back().zip(slots.next_back());
        for (part, slot) in parts.zip(slots) {
            s.spawn(move |_| *slot = Some(f(part)));
        }
        if let Some((part, slot)) = mine {
            *slot = Some(f(part));
        }
    });
    out.into_iter()
        .map(|r| r.expect("every part ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_cover_every_robot_once_in_order() {
        for n in [0, 1, 2, 63, 64, 257, 1024] {
            for parts in [1, 2, 3, 8] {
                for ranges in [even(n, parts), triangle(n, parts)] {
                    assert_eq!(ranges.first().map_or(0, |r| r.start), 0);
                    assert_eq!(ranges.last().map_or(0, |r| r.end), n);
                    assert!(ranges.windows(2).all(|w| w[0].end == w[1].start));
                }
            }
        }
    }

    #[test]
    fn a_triangle_s_runs_hold_about_as_many_pairs() {
        let n = 1024;
        let ranges = triangle(n, 2);
        let pairs = |r: &Range<usize>| r.clone().map(|i| n - 1 - i).sum::<usize>();
        let (a, b) = (pairs(&ranges[0]), pairs(&ranges[1]));
        assert!(a.abs_diff(b) < n, "{a} and {b}");
        assert!(
            ranges[0].len() < ranges[1].len(),
            "the first rows are the longest"
        );
    }

    #[test]
    fn a_panic_in_a_part_reaches_the_caller_with_its_message() {
        let pool = pool(3).unwrap();
        for failing in [1, 3] {
            let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run(Some(&pool), vec![1, 2, 3], |p| {
                    assert!(p != failing, "part {p} failed");
                });
            }))
            .unwrap_err();
            assert_eq!(
                caught.downcast_ref::<String>().unwrap(),
                &format!("part {failing} failed")
            );
        }
        assert_eq!(run(Some(&pool), vec![1, 2, 3], |p| p * 10), [10, 20, 30]);
        assert_eq!(run(None, vec![1, 2], |p| p + 1), [2, 3]);
    }
}
