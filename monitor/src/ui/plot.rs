//! The plot: robots relative to the swarm centre with `r_conv` (Fig. 4.3), or relative to the
//! selected robot with the band circles (Fig. 4.2), with short trails, on a braille canvas.

use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::widgets::Block;
use ratatui::widgets::canvas::{Canvas, Circle, Points};

use super::behaviour_color;
use crate::app::{App, View};
use swarm_common::id::{IdVec, RobotId};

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
    let circles: Vec<(f64, Color)> = match app.view {
        View::Swarm => vec![(r_conv, Color::Gray)],
        // Reference circles are grey, never a robot's or a behaviour's colour.
        View::Relative => vec![(inner, Color::DarkGray), (outer, Color::Gray)],
    };
    for (r, _) in &circles {
        extent = extent.max(*r);
    }
    let extent = extent * 1.1;
    let behaviours: Vec<(f64, f64, Color)> = current
        .iter()
        .filter_map(|&(i, x, y)| app.robots[i].map(|p| (x, y, behaviour_color(p.behaviour()))))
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
            for &(r, color) in &circles {
                ctx.draw(&Circle {
                    x: 0.0,
                    y: 0.0,
                    radius: r,
                    color,
                });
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
        })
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
