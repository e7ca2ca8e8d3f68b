//! Separations: a matrix coloured by band for up to 16 robots; beyond that the distribution of
//! all pairwise distances and the worst pairs.

use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

use super::behaviour_color;
use crate::app::App;
use swarm_common::model::controller::norm;
use swarm_common::model::id::RobotId;
use swarm_common::model::state::{Behaviour, Pose};
use swarm_common::run::flocking::FlockingTrack;

/// Largest swarm shown as a matrix.
pub const MATRIX_MAX: usize = 16;

/// A distance coloured as the behaviour it causes: repulsion, attraction or free action, in the
/// colours the table and the figures give those behaviours.
fn band_color(d: f64, inner: f64, outer: f64) -> Color {
    behaviour_color(if d < inner {
        Behaviour::Repulsion
    } else if d >= outer {
        Behaviour::Attraction
    } else {
        Behaviour::Free
    })
}

/// The separations widget, for a panel `width` cells wide: the matrix's cells narrow (to whole
/// metres at the narrowest) so that 16 robots fit 80 columns.
pub fn separations(app: &App, width: u16) -> Paragraph<'static> {
    let (inner, outer) = app.bands();
    let pos = app.positions();
    // The model's own distance, so a separation here reads as the robots decided on it.
    let dist = |i: RobotId, j: RobotId| match (pos[i], pos[j]) {
        (Some(a), Some(b)) => Some(norm(a.0 - b.0, a.1 - b.1)),
        _ => None,
    };
    let n = pos.len();
    let title = format!(" separations (red < {inner}, green between, blue >= {outer}) ");
    let mut lines = vec![flocking_line(app)];
    if n <= MATRIX_MAX {
        let room = usize::from(width.saturating_sub(2)).saturating_sub(5);
        let w = [6, 5, 4].into_iter().find(|w| n * w <= room).unwrap_or(4);
        let decimals = usize::from(w > 4);
        let mut head = vec![Span::raw("     ")];
        head.extend(RobotId::all(n).map(|j| Span::raw(format!("{j:>w$}"))));
        lines.push(Line::from(head));
        for i in RobotId::all(n) {
            let mut row = vec![Span::raw(format!("{i:>4} "))];
            for j in RobotId::all(n) {
                row.push(match (i == j, dist(i, j)) {
                    (true, _) => Span::raw(format!("{:>w$}", "·")),
                    (false, Some(d)) => Span::styled(
                        format!("{d:>w$.decimals$}"),
                        Style::default().fg(band_color(d, inner, outer)),
                    ),
                    (false, None) => Span::raw(format!("{:>w$}", "-")),
                });
            }
            lines.push(Line::from(row));
        }
    } else {
        // One pass over the pairs into fixed-size tallies: nothing is allocated per pair,
        // which at 1,024 robots would be half a million entries every frame.
        let mut tally = PairTally::new(2.0 * outer);
        // A flat list of the robots on screen and a plain square root: at 1,024 robots the
        // half a million pairs are most of a frame, and the last bit of the model's own
        // distance does not show at two decimals.
        let at: Vec<(RobotId, f64, f64)> = RobotId::all(n)
            .filter_map(|id| pos[id].map(|(x, y)| (id, x, y)))
            .collect();
        for (k, &(i, xi, yi)) in at.iter().enumerate() {
            for &(j, xj, yj) in &at[k + 1..] {
                let (dx, dy) = (xi - xj, yi - yj);
                tally.add((dx * dx + dy * dy).sqrt(), i, j, inner, outer);
            }
        }
        lines.push(Line::from(vec![
            Span::raw(format!("{} pairs: ", tally.pairs)),
            Span::styled(
                format!("{} < r_rep  ", tally.below),
                Style::default().fg(behaviour_color(Behaviour::Repulsion)),
            ),
            Span::styled(
                format!("{} between  ", tally.pairs - tally.below - tally.beyond),
                Style::default().fg(behaviour_color(Behaviour::Free)),
            ),
            Span::styled(
                format!("{} >= r_att", tally.beyond),
                Style::default().fg(behaviour_color(Behaviour::Attraction)),
            ),
        ]));
        lines.push(histogram(&tally, inner, outer));
        let fmt = |v: &[(f64, RobotId, RobotId)]| {
            v.iter()
                .map(|(d, i, j)| format!("{i}-{j} {d:.2}"))
                .collect::<Vec<_>>()
                .join("  ")
        };
        lines.push(Line::from(format!("closest:  {}", fmt(&tally.closest))));
        lines.push(Line::from(format!("farthest: {}", fmt(&tally.farthest))));
    }
    Paragraph::new(lines).block(Block::bordered().title(title))
}

/// The flocking metrics of the poses on screen: the order parameter, the connected components,
/// the closest pair and the pairs in contact, as the run's summary measures them at every step.
fn flocking_line(app: &App) -> Line<'static> {
    let Some(cfg) = app.announcement.as_ref().map(|a| &a.config) else {
        return Line::from("flocking: no world yet");
    };
    let robots: Vec<(RobotId, Pose)> = app
        .robots
        .iter()
        .filter_map(|(id, p)| p.as_ref().map(|p| (id, p.state().pose)))
        .collect();
    // λ₂ of a frame costs O(n³): a monitor redrawing 20 times a second measures it for small
    // swarms only.
    let mut track =
        FlockingTrack::new(cfg.link_radius(), cfg.robot_radius_m).with_lambda_up_to(128);
    track.observe(&robots, |i, j| {
        let (a, b) = (robots[i].1, robots[j].1);
        let (dx, dy) = (a.x - b.x, a.y - b.y);
        (dx * dx + dy * dy).sqrt()
    });
    let Some(f) = track.summary() else {
        return Line::from("flocking: no poses yet");
    };
    // One screen has no step before it: each robot's velocity is its command along its heading
    // (a negative v drives backwards), which is what its next step moves it by.
    let moving = app.robots.iter().filter_map(|(_, p)| {
        p.as_ref()
            .map(|p| (p.v * p.theta.cos(), p.v * p.theta.sin()))
    });
    let order = swarm_common::run::flocking::order_of(moving)
        .map_or_else(|| "-".to_owned(), |o| format!("{o:.3}"));
    Line::from(format!(
        "order {order}   polarisation {:.3}   components {} (link {} m)   λ₂ {}   closest {}   in contact {} (radius {} m)",
        f.polarisation_mean,
        f.components_max,
        f.link_radius_m,
        f.algebraic_connectivity_mean
            .map_or_else(|| "-".to_owned(), |l| format!("{l:.3}")),
        f.min_separation
            .map_or_else(|| "-".to_owned(), |d| format!("{d:.2} m")),
        f.collisions,
        f.robot_radius_m
    ))
}

/// Bins of the distance histogram.
const BINS: usize = 48;
/// Pairs listed as closest and as farthest.
const LISTED: usize = 5;

/// What the separations widget shows of all pairs, gathered in one pass with fixed storage.
struct PairTally {
    pairs: usize,
    below: usize,
    beyond: usize,
    /// Histogram from 0 to `top`, metres.
    top: f64,
    counts: [usize; BINS],
    /// The closest pairs, nearest first.
    closest: Vec<(f64, RobotId, RobotId)>,
    /// The farthest pairs, farthest first.
    farthest: Vec<(f64, RobotId, RobotId)>,
}

impl PairTally {
    fn new(top: f64) -> Self {
        Self {
            pairs: 0,
            below: 0,
            beyond: 0,
            top: top.max(1e-9),
            counts: [0; BINS],
            closest: Vec::with_capacity(LISTED + 1),
            farthest: Vec::with_capacity(LISTED + 1),
        }
    }

    fn add(&mut self, d: f64, i: RobotId, j: RobotId, inner: f64, outer: f64) {
        self.pairs += 1;
        self.below += usize::from(d < inner);
        self.beyond += usize::from(d >= outer);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let b = ((d / self.top) * BINS as f64)
            .floor()
            .clamp(0.0, (BINS - 1) as f64) as usize;
        self.counts[b] += 1;
        keep(&mut self.closest, (d, i, j), |a, b| a < b);
        keep(&mut self.farthest, (d, i, j), |a, b| a > b);
    }
}

/// Inserts `pair` into `list` (ordered by `before`) if it ranks among the first [`LISTED`].
fn keep(
    list: &mut Vec<(f64, RobotId, RobotId)>,
    pair: (f64, RobotId, RobotId),
    before: impl Fn(f64, f64) -> bool,
) {
    if list.len() == LISTED && !list.last().is_some_and(|l| before(pair.0, l.0)) {
        return;
    }
    let at = list
        .iter()
        .position(|l| before(pair.0, l.0))
        .unwrap_or(list.len());
    list.insert(at, pair);
    list.truncate(LISTED);
}

/// A one-line histogram of the distances from 0 to twice the outer band, in block characters.
fn histogram(tally: &PairTally, inner: f64, outer: f64) -> Line<'static> {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let (top, counts) = (tally.top, &tally.counts);
    let max = counts.iter().copied().max().unwrap_or(0).max(1);
    let mut spans = vec![Span::raw("0 ")];
    for (b, &c) in counts.iter().enumerate() {
        let mid = (b as f64 + 0.5) / BINS as f64 * top;
        let bar = if c == 0 {
            ' '
        } else {
            BARS[(c * (BARS.len() - 1)).div_ceil(max).min(BARS.len() - 1)]
        };
        spans.push(Span::styled(
            bar.to_string(),
            Style::default().fg(band_color(mid, inner, outer)),
        ));
    }
    spans.push(Span::raw(format!(" {top:.0} m")));
    Line::from(spans)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::synthetic;
    use swarm_ipc::wire::PoseMsg;

    fn line_text(app: &App) -> String {
        flocking_line(app)
            .spans
            .iter()
            .map(|s| s.content.as_ref())
            .collect()
    }

    #[test]
    fn issue_14_the_flocking_line_reads_the_poses_on_screen() {
        let mut app = synthetic(4);
        // Every robot heading the same way; robots 1 and 2 touching, 3 and 4 far off alone.
        let at = [(0.0, 0.0), (0.6, 0.0), (100.0, 0.0), (-100.0, 0.0)];
        for (i, (x, y)) in at.into_iter().enumerate() {
            let id = RobotId::from_index(i);
            let mut p: PoseMsg = app.robots[id].unwrap();
            (p.x, p.y, p.theta, p.step) = (x, y, 0.7, p.step + 1);
            app.ingest_pose(&p);
        }
        let text = line_text(&app);
        for needle in [
            "order 1.000",
            "components 3 (link 25 m)",
            "closest 0.60 m",
            "in contact 1",
        ] {
            assert!(text.contains(needle), "{needle} not in {text}");
        }
    }
}
