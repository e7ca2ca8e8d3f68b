//! The header: swarm, run, tick, speed, robots and the world's state.

use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

use swarm_common::run::event::EventKind;

use crate::app::{App, WorldState};

/// The header widget.
pub fn header(app: &App) -> Paragraph<'static> {
    let state_color = match app.state {
        WorldState::Running => Color::Green,
        WorldState::Paused | WorldState::Waiting => Color::Yellow,
        WorldState::NoWorld | WorldState::Finished => Color::Gray,
        WorldState::Gone | WorldState::LinkDown => Color::Red,
    };
    let mut spans = vec![
        Span::styled(
            format!(" {} ", app.swarm),
            Style::default().add_modifier(Modifier::BOLD),
        ),
        Span::styled(
            format!("[{}]", app.state.label()),
            Style::default().fg(state_color),
        ),
    ];
    if let Some(a) = &app.announcement {
        let c = &a.config;
        let how = if a.replay {
            "replay"
        } else {
            a.topology.name()
        };
        spans.push(format!("  {} ({}, {how})", c.preset, c.model.name()).into());
    }
    let mut second = Vec::new();
    if let Some(s) = &app.status {
        let alive = app
            .robots
            .values()
            .iter()
            .filter(|r| r.is_some())
            .count()
            .min(s.alive as usize);
        second.push(Span::raw(format!(
            " tick {}  t = {:.2} s  {:.0} ticks/s  x{:.2} real time  robots {}/{}",
            s.tick,
            s.tick as f64 * s.dt_s,
            s.ticks_per_s,
            s.ticks_per_s * s.dt_s,
            alive,
            s.robots
        )));
        if s.run_state() == Ok(swarm_ipc::wire::RunState::Waiting) {
            second.push(format!("  ({} joined)", s.joined).into());
        }
        second.push(
            if s.rate_hz > 0.0 {
                format!("  pace {} Hz", s.rate_hz)
            } else {
                "  pace: unlimited".to_owned()
            }
            .into(),
        );
    } else if app.state == WorldState::NoWorld {
        second.push(format!(" waiting for a world on swarm '{}'", app.swarm).into());
    }
    let mut third = Vec::new();
    if let Some((tick, id, kind, detail)) = &app.last_event {
        let colour = match kind {
            EventKind::Died | EventKind::Hung | EventKind::Quarantined | EventKind::Evicted => {
                Color::Yellow
            }
            EventKind::Joined | EventKind::Rejoined => Color::Gray,
        };
        third.push(Span::styled(
            format!(" tick {tick}: robot {id} {}: {detail}", kind.name()),
            Style::default().fg(colour),
        ));
    }
    Paragraph::new(vec![
        Line::from(spans),
        Line::from(second),
        Line::from(third),
    ])
    .block(Block::new())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::buffer::Buffer;
    use ratatui::layout::Rect;
    use ratatui::widgets::Widget;

    #[test]
    fn an_empty_monitor_says_it_waits_for_a_world() {
        let app = App::new(&"demo".parse().unwrap());
        let area = Rect::new(0, 0, 60, 3);
        let mut buf = Buffer::empty(area);
        header(&app).render(area, &mut buf);
        let text: String = (0..3)
            .map(|y| {
                (0..60)
                    .map(|x| buf[(x, y)].symbol().to_owned())
                    .collect::<String>()
                    + "\n"
            })
            .collect();
        assert!(text.contains("demo [no world yet]"), "{text}");
        assert!(
            text.contains("waiting for a world on swarm 'demo'"),
            "{text}"
        );
        assert_eq!(buf[(6, 0)].fg, Color::Gray);
    }
}
