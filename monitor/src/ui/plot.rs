//! The plot: robots relative to the swarm centre with `r_conv` (Fig. 4.3), or relative to the
//! selected robot with the band circles (Fig. 4.2), with short trails, on a braille canvas.

use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::widgets::Block;
use ratatui::widgets::canvas::{Canvas, Circle, Points};

use super::behaviour_color;
use crate::app::{App, View};
use swarm_common::model::id::{IdVec, RobotId};

/// Up to this many robots each is labelled with its id.
const LABELLED_UP_TO: usize = 16;

/// The plot widget.
pub fn plot(app: &App) -> Canvas<'static, impl Fn(&mut ratatui::widgets::canvas::Context<'_>)> {
    let (inner, outer) = app.bands();
    let r_conv = app.announcement.as_ref().map_or(0.0, |a| a.config.r_conv());
    let selected = app.selected;
    // Every trail frame, made relative to the frame's centre (swarm view) or to the selected
    // robot's position in that frame (relative view).
    let mut trails: Vec<(f64, f64)> = Vec::new();
    let mut extent: f64 = 1.0;
    for frame in &app.history {
        let origin = match app.view {
            View::Swarm => centre(frame),
            View::Relative => frame.get(selected).copied().flatten(),
        };
        let Some((ox, oy)) = origin else { continue };
        for (id, p) in frame.iter() {
            if let Some((x, y)) = p
                && !(app.view == View::Relative && id == selected)
            {
                trails.push((x - ox, y - oy));
            }
        }
    }
    let current: Vec<(RobotId, f64, f64)> = {
        let latest = app.positions();
        let origin = match app.view {
            View::Swarm => centre(&latest),
            View::Relative => latest.get(selected).copied().flatten(),
        };
        origin.map_or_else(Vec::new, |(ox, oy)| {
            latest
                .iter()
                .filter_map(|(id, p)| p.map(|(x, y)| (id, x - ox, y - oy)))
                .collect()
        })
    };
    for (x, y) in trails
        .iter()
        .copied()
        .chain(current.iter().map(|&(_, x, y)| (x, y)))
    {
        extent = extent.max(x.abs()).max(y.abs());
    }
    let circles = reference_circles(app.view, r_conv, (inner, outer));
    for (r, _, _) in &circles {
        extent = extent.max(*r);
    }
    let extent = extent * 1.1;
    let behaviours: Vec<(f64, f64, Color)> = current
        .iter()
        .filter_map(|&(i, x, y)| app.robots[i].map(|p| (x, y, behaviour_color(p.behaviour()))))
        .collect();
    // Every robot's id beside it in a small swarm, the selected robot's in any.
    let labels: Vec<(f64, f64, String, Color)> = current
        .iter()
        .filter(|&&(i, _, _)| current.len() <= LABELLED_UP_TO || i == selected)
        .map(|&(i, x, y)| {
            let (r, g, b) = swarm_common::run::palette::robot(i);
            (x + extent / 30.0, y, i.to_string(), Color::Rgb(r, g, b))
        })
        .collect();
    // The scale: the plot spans ±extent metres on both axes. (Robots are rings, trails dots.)
    let title = match app.view {
        View::Swarm => format!(" relative to the swarm centre (±{extent:.0} m) "),
        View::Relative => format!(" relative to robot {selected} (±{extent:.0} m) "),
    };

    Canvas::default()
        .block(Block::bordered().title(title))
        .marker(Marker::Braille)
        .x_bounds([-extent, extent])
        .y_bounds([-extent, extent])
        .paint(move |ctx| {
            for &(r, color, name) in &circles {
                ctx.draw(&Circle {
                    x: 0.0,
                    y: 0.0,
                    radius: r,
                    color,
                });
                let d = r * std::f64::consts::FRAC_1_SQRT_2;
                ctx.print(d, d, ratatui::text::Line::styled(name, color));
            }
            ctx.draw(&Points {
                coords: &trails,
                color: Color::DarkGray,
            });
            ctx.layer();
            // A robot is a small ring in its behaviour's colour with a dot at its centre, so it
            // stands out from the grey dots of the trails.
            for &(x, y, color) in &behaviours {
                ctx.draw(&Circle {
                    x,
                    y,
                    radius: extent / 60.0,
                    color,
                });
                ctx.draw(&Points {
                    coords: &[(x, y)],
                    color,
                });
            }
            for (x, y, id, color) in &labels {
                ctx.print(*x, *y, ratatui::text::Line::styled(id.clone(), *color));
            }
        })
}

/// Reference circles are grey, never a robot's or a behaviour's colour; each is named where it
/// crosses the diagonal, so two greys need no legend to be told apart.
fn reference_circles(
    view: View,
    r_conv: f64,
    (inner, outer): (f64, f64),
) -> Vec<(f64, Color, &'static str)> {
    match view {
        View::Swarm => vec![(r_conv, Color::Gray, "r_conv")],
        View::Relative => vec![
            (inner, Color::DarkGray, "r_rep"),
            (outer, Color::Gray, "r_att"),
        ],
    }
}

fn centre(frame: &IdVec<Option<(f64, f64)>>) -> Option<(f64, f64)> {
    let seen: Vec<(f64, f64)> = frame.values().iter().flatten().copied().collect();
    if seen.is_empty() {
        return None;
    }
    let n = seen.len() as f64;
    Some((
        seen.iter().map(|p| p.0).sum::<f64>() / n,
        seen.iter().map(|p| p.1).sum::<f64>() / n,
    ))
}
