//! The table of robots: state in colour, pose, command, live BSRT, peers, switches, liveness.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::Span;
use ratatui::widgets::{Block, Cell, Row, Table, TableState};

use super::behaviour_color;
use crate::app::{App, Liveness};

/// Draws the table into `area`, keeping the selected robot in view.
pub fn robot_table(frame: &mut Frame, app: &App, area: Rect) {
    let tick = app.status.map_or(0, |s| s.tick);
    let header = Row::new([
        "id", "pid", "state", "x", "y", "θ", "v", "ω", "BSRT %", "near", "far", "sw", "live",
    ])
    .style(Style::default().add_modifier(Modifier::BOLD));
    let order = app.order();
    let rows = order.iter().map(|&id| {
        let Some(p) = app.robots[id] else {
            return Row::new(vec![
                Cell::from(id.to_string()),
                Cell::from("-"),
                Cell::from("not seen"),
            ]);
        };
        let b = p.behaviour();
        let bsrt: Vec<String> = app
            .bsrt(&p)
            .iter()
            .map(|(_, v)| format!("{v:.0}"))
            .collect();
        let live = match app.liveness(id) {
            Liveness::OutSince(t) => format!("out since {t}"),
            Liveness::Rejoined(t) => format!("rejoined {t}"),
            _ if p.step + 1 < tick => format!("quiet since {}", p.step),
            _ => "alive".to_owned(),
        };
        let sep = |v: f64| {
            if p.separation().is_some() {
                format!("{v:.1}")
            } else {
                "-".to_owned()
            }
        };
        Row::new(vec![
            Cell::from(id.to_string()),
            // A replay speaks for robots that have no process.
            Cell::from(if p.pid == 0 {
                "-".to_owned()
            } else {
                p.pid.to_string()
            }),
            Cell::from(Span::styled(
                b.name(),
                Style::default().fg(behaviour_color(b)),
            )),
            Cell::from(format!("{:.2}", p.x)),
            Cell::from(format!("{:.2}", p.y)),
            Cell::from(format!("{:.1}", p.theta)),
            Cell::from(format!("{:.1}", p.v)),
            Cell::from(format!("{:.1}", p.omega)),
            Cell::from(bsrt.join("/")),
            Cell::from(sep(p.nearest)),
            Cell::from(sep(p.farthest)),
            Cell::from(p.switches.to_string()),
            Cell::from(live),
        ])
    });
    let widths = [
        Constraint::Length(4),
        Constraint::Length(6),
        Constraint::Length(11),
        Constraint::Length(7),
        Constraint::Length(7),
        Constraint::Length(6),
        Constraint::Length(6),
        Constraint::Length(6),
        Constraint::Length(9),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Min(5),
    ];
    let legend = app
        .model()
        .map(|m| {
            swarm_common::sim::model_behaviours(m)
                .iter()
                .map(|b| &b.name()[..3])
                .collect::<Vec<_>>()
                .join("/")
        })
        .unwrap_or_default();
    let title = format!(" robots (sorted by {}; BSRT {legend}) ", app.sort.label());
    let table = Table::new(rows, widths)
        .header(header)
        .block(Block::bordered().title(title))
        .row_highlight_style(Style::default().add_modifier(Modifier::REVERSED));
    let mut state = TableState::default().with_selected(Some(app.selected_row()));
    frame.render_stateful_widget(table, area, &mut state);
}
