//! A uniform grid of square cells over a swarm's positions: the robots near a point without
//! looking at every robot. Cells are a hair wider than the reach they are built for, so two
//! points within the reach never lie two cells apart however the divisions round, and every
//! robot within the reach of a point is in the 3 × 3 cells around it. A caller that then
//! measures each candidate exactly gets what looking at every robot gives, to the bit.

use crate::model::geometry::Position;

/// The robots of one step sorted by cell, rebuilt every step (the allocations are kept).
///
/// Where the robots' cells span a rectangle of not many more cells than robots (a flock), the
/// cells are a dense array in rows, and the three cells of a row around a point are one run of
/// it: a lookup is three reads. Elsewhere (a few robots far apart) the robots are a list
/// sorted by cell, searched.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grid {
    /// A cell's side, metres.
    cell: f64,
    /// How many cells on each side of a point's own a lookup spans: cells are `1 / span` of
    /// the reach.
    span: i64,
    /// Each robot's cell, by index.
    keys: Vec<(i64, i64)>,
    /// The dense layout, if the cells allow one.
    dense: Option<Dense>,
    /// Each robot's cell as (y, x) and its index, sorted (without a dense layout): the robots
    /// of one row of cells lie together, in ascending x key, as in the dense rows.
    cells: Vec<((i64, i64), u32)>,
}

/// Cells in rows from the lowest key: cell (x, y) is `(y − y0) · width + (x − x0)`.
#[derive(Clone, Debug, Default, PartialEq)]
struct Dense {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
    width: usize,
    /// Where each cell's robots begin in `order` (one more entry than cells).
    starts: Vec<u32>,
    /// The robots' indices, cell by cell, ascending within a cell.
    order: Vec<u32>,
    /// Where the next robot of each cell goes, while building.
    next: Vec<u32>,
}

/// Most cells a dense layout has per robot (and a few more for small swarms).
const CELLS_PER_ROBOT: usize = 4;

impl Grid {
    /// Sorts `positions` into cells for a reach of `reach` metres (> 0).
    ///
    /// # Panics
    /// If there are more positions than a `u32` counts.
    pub fn build(&mut self, reach: f64, positions: impl IntoIterator<Item = Position>) {
        self.build_fine(reach, 1, positions);
    }

    /// [`Self::build`] with cells `1 / span` of the reach wide, which a lookup spans `span`
    /// of on each side: fewer candidates beyond the reach, for more rows to read.
    pub fn build_fine(
        &mut self,
        reach: f64,
        span: u8,
        positions: impl IntoIterator<Item = Position>,
    ) {
        self.span = i64::from(span.max(1));
        self.cell = reach / self.span as f64 * (1.0 + 1e-6);
        let cell = self.cell;
        self.keys.clear();
        self.keys
            .extend(positions.into_iter().map(|p| key(cell, p)));
        let n = self.keys.len();
        assert!(
            u32::try_from(n).is_ok(),
            "a swarm's robots are counted in a u32"
        );
        let mut dense = self.dense.take().unwrap_or_default();
        if dense.build(&self.keys) {
            self.dense = Some(dense);
            self.cells.clear();
            return;
        }
        self.cells.clear();
        #[allow(clippy::cast_possible_truncation)] // checked above
        self.cells.extend(
            self.keys
                .iter()
                .enumerate()
                .map(|(i, &(x, y))| ((y, x), i as u32)),
        );
        self.cells.sort_unstable();
    }

    /// How many positions the grid holds.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Calls `f` with the index of every position in the cells around `at`, `span` on each
    /// side (in no particular order, each once): a superset of those within the reach of `at`.
    #[inline]
    pub fn for_each_near(&self, at: Position, mut f: impl FnMut(usize)) {
        let (cx, cy) = key(self.cell, at);
        let k = self.span;
        // A range of rows never names one twice, even where i64 saturates.
        for y in cy.saturating_sub(k)..=cy.saturating_add(k) {
            self.each_in_row(cx.saturating_sub(k), cx.saturating_add(k), y, &mut f);
        }
    }

    /// Calls `f` with every pair `(i, j)` of positions in one cell or in cells at most `span`
    /// apart on each axis, each pair once (in either order): the pairs within the reach, and
    /// some beyond. Half the looks of asking [`Self::for_each_near`] around every position.
    /// The pairs of one `i` come one after another, `i` ascending.
    #[inline]
    pub fn for_each_pair(&self, mut f: impl FnMut(usize, usize)) {
        let k = self.span;
        for (i, &(x, y)) in self.keys.iter().enumerate() {
            // Its own cell's later robots, the cells after it in its row, and the cells of the
            // rows above: every two cells near each other meet once. (A range of cells never
            // names one twice, even where i64 saturates.)
            self.each_in_row(x, x, y, |j| {
                if j > i {
                    f(i, j);
                }
            });
            if let Some(x1) = x.checked_add(1) {
                self.each_in_row(x1, x.saturating_add(k), y, |j| f(i, j));
            }
            if let Some(y1) = y.checked_add(1) {
                for row in y1..=y.saturating_add(k) {
                    self.each_in_row(x.saturating_sub(k), x.saturating_add(k), row, |j| f(i, j));
                }
            }
        }
    }

    /// Every robot in cells `(x0..=x1, y)`: a run of the dense rows, or of the list sorted by
    /// row and then column.
    #[inline]
    fn each_in_row(&self, x0: i64, x1: i64, y: i64, mut f: impl FnMut(usize)) {
        if let Some(d) = &self.dense {
            d.each_in_row(x0, x1, y, f);
            return;
        }
        let from = self.cells.partition_point(|e| e.0 < (y, x0));
        let to = from + self.cells[from..].partition_point(|e| e.0 <= (y, x1));
        for &(_, j) in &self.cells[from..to] {
            f(j as usize);
        }
    }

    /// The indices of [`Self::for_each_near`] but `skip` for which `keep` holds, in ascending
    /// order, into `out`.
    #[inline]
    pub fn near_sorted(
        &self,
        at: Position,
        skip: usize,
        keep: impl Fn(usize) -> bool,
        out: &mut Vec<usize>,
    ) {
        out.clear();
        self.for_each_near(at, |j| {
            if j != skip && keep(j) {
                out.push(j);
            }
        });
        out.sort_unstable();
    }
}

impl Dense {
    /// Lays `keys` out in rows, if their rectangle has few enough cells.
    fn build(&mut self, keys: &[(i64, i64)]) -> bool {
        let Some(&(x, y)) = keys.first() else {
            return false;
        };
        let (mut x0, mut y0, mut x1, mut y1) = (x, y, x, y);
        for &(x, y) in keys {
            (x0, x1) = (x0.min(x), x1.max(x));
            (y0, y1) = (y0.min(y), y1.max(y));
        }
        let most = (CELLS_PER_ROBOT * keys.len() + 1024) as u128;
        let (w, h) = (
            (i128::from(x1) - i128::from(x0) + 1).cast_unsigned(),
            (i128::from(y1) - i128::from(y0) + 1).cast_unsigned(),
        );
        if w.saturating_mul(h) > most {
            return false;
        }
        #[allow(clippy::cast_possible_truncation)] // at most `most` cells
        let (width, cells) = (w as usize, (w * h) as usize);
        (self.x0, self.y0, self.x1, self.y1, self.width) = (x0, y0, x1, y1, width);
        self.starts.clear();
        self.starts.resize(cells + 1, 0);
        for &(x, y) in keys {
            let c = self.cell(x, y);
            self.starts[c + 1] += 1;
        }
        for c in 0..cells {
            self.starts[c + 1] += self.starts[c];
        }
        // A counting sort: robots go in index order, so each cell's list ascends.
        self.order.clear();
        self.order.resize(keys.len(), 0);
        let mut next = std::mem::take(&mut self.next);
        next.clear();
        next.extend_from_slice(&self.starts);
        for (i, &(x, y)) in keys.iter().enumerate() {
            let c = self.cell(x, y);
            #[allow(clippy::cast_possible_truncation)] // a u32 counts the robots
            {
                self.order[next[c] as usize] = i as u32;
            }
            next[c] += 1;
        }
        self.next = next;
        true
    }

    /// Every robot in cells `(x0..=x1, y)`, as much of them as lies in the rectangle.
    #[inline]
    fn each_in_row(&self, x0: i64, x1: i64, y: i64, mut f: impl FnMut(usize)) {
        let (x0, x1) = (x0.max(self.x0), x1.min(self.x1));
        if x0 > x1 || y < self.y0 || y > self.y1 {
            return;
        }
        let first = self.cell(x0, y);
        #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)] // x0 <= x1 in a row
        let last = first + (x1 - x0) as usize;
        let (from, to) = (self.starts[first], self.starts[last + 1]);
        for &j in &self.order[from as usize..to as usize] {
            f(j as usize);
        }
    }

    /// The index of cell (x, y), which lies in the rectangle.
    #[inline]
    #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)] // inside the rectangle
    fn cell(&self, x: i64, y: i64) -> usize {
        (y - self.y0) as usize * self.width + (x - self.x0) as usize
    }
}

/// The cell of `p` for cells `cell` metres wide.
#[inline]
fn key(cell: f64, p: Position) -> (i64, i64) {
    // Far cells merge (`as` saturates; NaN is cell 0): more candidates, none missed.
    #[allow(clippy::cast_possible_truncation)]
    ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::distance;
    use crate::model::rng::Mt19937;

    #[test]
    fn every_point_within_the_reach_is_a_candidate() {
        let mut rng = Mt19937::from_u32(5);
        for (n, side, reach) in [(200, 100.0, 7.5), (500, 40.0, 3.0), (50, 1e-3, 1e-4)] {
            let points: Vec<Position> = (0..n)
                .map(|_| {
                    Position::new(side * (rng.next_f64() - 0.5), side * (rng.next_f64() - 0.5))
                })
                .collect();
            let mut grid = Grid::default();
            grid.build(reach, points.iter().copied());
            let mut near = Vec::new();
            for (i, &p) in points.iter().enumerate() {
                grid.near_sorted(p, i, |_| true, &mut near);
                let within: Vec<usize> = (0..n)
                    .filter(|&j| j != i && distance(p, points[j]) <= reach)
                    .collect();
                assert!(within.iter().all(|j| near.binary_search(j).is_ok()));
                assert!(near.windows(2).all(|w| w[0] < w[1]), "ascending, each once");
                assert!(near.len() < n - 1 || n < 60, "a grid, not every point");
            }
            assert!(
                grid.dense.is_some(),
                "a swarm spread evenly is laid out densely"
            );
        }
    }

    #[test]
    fn issue_25_finer_cells_find_every_point_within_the_reach_too() {
        let mut rng = Mt19937::from_u32(11);
        let points: Vec<Position> = (0..400)
            .map(|_| Position::new(90.0 * rng.next_f64(), 90.0 * rng.next_f64()))
            .collect();
        let reach = 7.0;
        let (mut coarse, mut fine) = (Grid::default(), Grid::default());
        coarse.build(reach, points.iter().copied());
        fine.build_fine(reach, 2, points.iter().copied());
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let within = |i: usize, j: usize| distance(points[i], points[j]) <= reach;
        let mut fewer = 0;
        for (i, &p) in points.iter().enumerate() {
            coarse.near_sorted(p, i, |_| true, &mut a);
            fine.near_sorted(p, i, |_| true, &mut b);
            let keep = |v: &[usize]| {
                v.iter()
                    .copied()
                    .filter(|&j| within(i, j))
                    .collect::<Vec<_>>()
            };
            assert_eq!(keep(&a), keep(&b), "robot {i}");
            fewer += a.len() - b.len().min(a.len());
        }
        assert!(fewer > 0, "finer cells give fewer candidates");
    }

    #[test]
    fn every_pair_within_the_reach_is_met_once() {
        let mut rng = Mt19937::from_u32(8);
        // A flock, and a cluster with a few robots far off (too many cells for a dense layout).
        let cases = [(300, 120.0, 9.0, true), (60, 1e7, 1e4, false)];
        for ((n, side, reach, dense), span) in cases.into_iter().flat_map(|c| [(c, 1), (c, 2)]) {
            let points: Vec<Position> = (0..n)
                .map(|i| {
                    let side = if dense || i % 10 == 0 { side } else { 4e4 };
                    Position::new(side * (rng.next_f64() - 0.5), side * (rng.next_f64() - 0.5))
                })
                .collect();
            let mut grid = Grid::default();
            grid.build_fine(reach, span, points.iter().copied());
            assert_eq!(grid.dense.is_some(), dense);
            let mut met = std::collections::HashMap::new();
            grid.for_each_pair(|i, j| {
                assert_ne!(i, j);
                *met.entry((i.min(j), i.max(j))).or_insert(0) += 1;
            });
            assert!(met.values().all(|&c| c == 1), "each pair once");
            for i in 0..n {
                for j in i + 1..n {
                    if distance(points[i], points[j]) <= reach {
                        assert!(met.contains_key(&(i, j)), "{i} and {j}");
                    }
                }
            }
            assert!(met.len() < n * (n - 1) / 4, "a grid, not every pair");
        }
    }

    #[test]
    fn points_at_the_ends_of_the_plane_and_nan_are_still_found() {
        let points = [
            Position::new(f64::MAX, 0.0),
            Position::new(f64::MAX, 0.5),
            Position::new(-f64::MAX, f64::MIN),
            Position::new(f64::NAN, 0.0),
            Position::new(0.0, 0.0),
        ];
        let mut grid = Grid::default();
        grid.build(1.0, points.iter().copied());
        let mut near = Vec::new();
        grid.near_sorted(points[0], 0, |_| true, &mut near);
        assert_eq!(near, [1]);
        grid.near_sorted(points[4], 4, |_| true, &mut near);
        assert_eq!(
            near,
            [3],
            "NaN lands in cell 0, where nothing is within reach of it"
        );
        assert!(
            grid.dense.is_none(),
            "a plane's width of cells is searched, not laid out"
        );
    }
}
