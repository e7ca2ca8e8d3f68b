//! Separations: a matrix coloured by band for up to 16 robots; beyond that the distribution of
//! all pairwise distances and the worst pairs.

use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

use crate::app::App;
use swarm_common::controller::norm;
use swarm_common::id::RobotId;

/// Largest swarm shown as a matrix.
pub const MATRIX_MAX: usize = 16;

fn band_color(d: f64, inner: f64, outer: f64) -> Color {
    if d < inner {
        Color::Red
    } else if d >= outer {
        Color::Blue
    } else {
        Color::Green
    }
}

/// The separations widget.
pub fn separations(app: &App) -> Paragraph<'static> {
    let (inner, outer) = app.bands();
    let pos = app.positions();
    // The model's own distance, so a separation here reads as the robots decided on it.
    let dist = |i: RobotId, j: RobotId| match (pos[i], pos[j]) {
        (Some(a), Some(b)) => Some(norm(a.0 - b.0, a.1 - b.1)),
        _ => None,
    };
    let n = pos.len();
    let title = format!(" separations (red < {inner}, green between, blue >= {outer}) ");
    let mut lines = Vec::new();
    if n <= MATRIX_MAX {
        let mut head = vec![Span::raw("     ")];
        head.extend(RobotId::all(n).map(|j| Span::raw(format!("{j:>6}"))));
        lines.push(Line::from(head));
        for i in RobotId::all(n) {
            let mut row = vec![Span::raw(format!("{i:>4} "))];
            for j in RobotId::all(n) {
                row.push(match (i == j, dist(i, j)) {
                    (true, _) => Span::raw(format!("{:>6}", "·")),
                    (false, Some(d)) => Span::styled(
                        format!("{d:>6.1}"),
                        Style::default().fg(band_color(d, inner, outer)),
                    ),
                    (false, None) => Span::raw(format!("{:>6}", "-")),
                });
            }
            lines.push(Line::from(row));
        }
    } else {
        let mut all: Vec<(f64, RobotId, RobotId)> = Vec::with_capacity(n * (n - 1) / 2);
        for i in RobotId::all(n) {
            for j in RobotId::all(n).skip(i.index() + 1) {
                if let Some(d) = dist(i, j) {
                    all.push((d, i, j));
                }
            }
        }
        let below = all.iter().filter(|p| p.0 < inner).count();
        let beyond = all.iter().filter(|p| p.0 >= outer).count();
        lines.push(Line::from(vec![
            Span::raw(format!("{} pairs: ", all.len())),
            Span::styled(
                format!("{below} < r_rep  "),
                Style::default().fg(Color::Red),
            ),
            Span::styled(
                format!("{} between  ", all.len() - below - beyond),
                Style::default().fg(Color::Green),
            ),
            Span::styled(
                format!("{beyond} >= r_att"),
                Style::default().fg(Color::Blue),
            ),
        ]));
        lines.push(histogram(&all, inner, outer));
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let fmt = |v: &[(f64, RobotId, RobotId)]| {
            v.iter()
                .map(|(d, i, j)| format!("{i}-{j} {d:.2}"))
                .collect::<Vec<_>>()
                .join("  ")
        };
        lines.push(Line::from(format!(
            "closest:  {}",
            fmt(&all[..all.len().min(5)])
        )));
        let far: Vec<_> = all.iter().rev().take(5).copied().collect();
        lines.push(Line::from(format!("farthest: {}", fmt(&far))));
    }
    Paragraph::new(lines).block(Block::bordered().title(title))
}

/// A one-line histogram of the distances from 0 to twice the outer band, in block characters.
fn histogram(all: &[(f64, RobotId, RobotId)], inner: f64, outer: f64) -> Line<'static> {
    const BINS: usize = 48;
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let top = (2.0 * outer).max(1e-9);
    let mut counts = [0usize; BINS];
    for (d, _, _) in all {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let b = ((d / top) * BINS as f64)
            .floor()
            .clamp(0.0, (BINS - 1) as f64) as usize;
        counts[b] += 1;
    }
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
