//! Drawing: one function from the [`App`] state to a frame, built from the widgets in `ui/`.

mod header;
mod plot;
mod separations;
mod table;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Wrap};
use swarm_common::model::state::Behaviour;

use crate::app::{App, Panel};

pub use header::header;
pub use plot::plot;
pub use separations::separations;
pub use table::robot_table;

/// The colour of a behaviour, everywhere.
pub fn behaviour_color(b: Behaviour) -> Color {
    let (r, g, bl) = swarm_common::run::palette::behaviour(b);
    Color::Rgb(r, g, bl)
}

/// The narrowest terminal that shows the table, the plot and the separations side by side.
const FULL_WIDTH: u16 = 100;

/// Draws the whole screen: every panel where they fit, else the one Tab picks, whole.
pub fn draw(frame: &mut Frame, app: &App) {
    let area = frame.area();
    let n = app.robots.len();
    // Borders, the flocking line and the matrix's head (or the tallies' five lines).
    let sep_height = if n <= 16 {
        u16::try_from(n).unwrap_or(16) + 4
    } else {
        10
    };
    // The header, a table of up to 16 robots, the separations and the key line.
    let full_height = 3 + (u16::try_from(n.min(16)).unwrap_or(16) + 3).max(6) + sep_height + 1;
    let compact = area.height < full_height || area.width < FULL_WIDTH;
    let [top, middle, bottom, keys] = Layout::vertical([
        Constraint::Length(3),
        Constraint::Min(6),
        Constraint::Length(if compact { 0 } else { sep_height.max(5) }),
        Constraint::Length(1),
    ])
    .areas(area);
    frame.render_widget(header(app), top);
    if compact {
        match app.panel {
            Panel::Robots => robot_table(frame, app, middle),
            Panel::Plot => frame.render_widget(plot(app), middle),
            Panel::Separations => frame.render_widget(separations(app, middle.width), middle),
        }
    } else {
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(64), Constraint::Percentage(36)])
                .areas(middle);
        robot_table(frame, app, left);
        frame.render_widget(plot(app), right);
        frame.render_widget(separations(app, bottom.width), bottom);
    }
    frame.render_widget(key_line(compact), keys);
    if app.help {
        help(frame, area);
    }
    if app.asking_quit {
        quit_question(frame, area);
    }
}

fn key_line(compact: bool) -> Paragraph<'static> {
    let k = |s: &'static str| Span::styled(s, Style::default().add_modifier(Modifier::BOLD));
    let mut keys = vec![
        k("q"),
        " quit  ".into(),
        k("↑↓"),
        " select  ".into(),
        k("v"),
        " view  ".into(),
        k("s"),
        " sort  ".into(),
        k("p"),
        " pause  ".into(),
        k("+/-"),
        " pace  ".into(),
    ];
    if compact {
        keys.extend([k("Tab"), " panel  ".into()]);
    }
    keys.extend([k("?"), " help".into()]);
    Paragraph::new(Line::from(keys))
}

fn centered(area: Rect, width: u16, height: u16) -> Rect {
    let w = width.min(area.width);
    let h = height.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

fn help(frame: &mut Frame, area: Rect) {
    let text = vec![
        Line::from("q         quit (asks whether to stop the swarm)"),
        Line::from("↑ ↓ PgUp PgDn   select a robot"),
        Line::from(
            "v         plot: swarm centre (Fig. 4.3) / relative to the selected robot (Fig. 4.2)",
        ),
        Line::from("s         sort the table: id, state, nearest peer, switches"),
        Line::from("Tab       on a small terminal: the table, the plot or the separations"),
        Line::from("p space   pause / resume the swarm"),
        Line::from("+ -       double / halve the pace (- from unpaced: real time)"),
        Line::from("? Esc     this help"),
        Line::from(""),
        Line::from("colours: repulsion red, attraction blue, free green, convergence yellow"),
        Line::from("separations: red < r_rep, green between, blue >= r_att"),
    ];
    let r = centered(area, 86, 14);
    frame.render_widget(Clear, r);
    frame.render_widget(
        Paragraph::new(text)
            .wrap(Wrap { trim: false })
            .block(Block::bordered().title(" help ")),
        r,
    );
}

fn quit_question(frame: &mut Frame, area: Rect) {
    let r = centered(area, 58, 4);
    frame.render_widget(Clear, r);
    let text = vec![
        Line::from("Stop the swarm too?"),
        Line::from("y: stop it and quit   n: leave it running   Esc: stay"),
    ];
    frame.render_widget(
        Paragraph::new(text).block(Block::bordered().title(" quit ")),
        r,
    );
}

#[cfg(test)]
mod tests {
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    use super::*;
    use crate::testing::synthetic;

    fn screen(app: &App, w: u16, h: u16) -> (String, ratatui::buffer::Buffer) {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        t.draw(|f| draw(f, app)).unwrap();
        let buf = t.backend().buffer().clone();
        let text = (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| buf[(x, y)].symbol().to_owned())
                    .collect::<String>()
                    + "\n"
            })
            .collect();
        (text, buf)
    }

    #[test]
    fn issue_12_the_whole_screen_never_cuts_a_number_at_80_or_120_columns() {
        let app = synthetic(4);
        for width in [80u16, 120] {
            let (text, _) = screen(&app, width, 30);
            for id in swarm_common::model::id::RobotId::all(4) {
                let p = app.robots[id].unwrap();
                let bsrt: Vec<String> = app
                    .bsrt(&p)
                    .iter()
                    .map(|(_, v)| format!("{v:.0}"))
                    .collect();
                assert!(text.contains(&bsrt.join("/")), "{width}:\n{text}");
                if text.contains(" x ") {
                    assert!(text.contains(&format!("{:.2}", p.x)), "{width}:\n{text}");
                }
            }
        }
    }

    #[test]
    fn four_robots_show_states_bsrt_the_matrix_and_the_plot() {
        let app = synthetic(4);
        let (text, buf) = screen(&app, 160, 40);
        assert!(text.contains("synthetic [running]"), "{text}");
        assert!(text.contains("tick 121"), "{text}");
        for needle in [
            "repulsion",
            "attraction",
            "free",
            "100/0/0",
            "0/100/0",
            "0/0/100",
            "relative to the swarm centre",
        ] {
            assert!(text.contains(needle), "missing {needle}:\n{text}");
        }
        // The matrix colours a pair in the free band green.
        let row = text
            .lines()
            .position(|l| l.contains("   1      ·"))
            .expect("matrix row of robot 1");
        let y = u16::try_from(row).unwrap();
        let x = (0..160u16)
            .find(|&x| buf[(x, y)].fg == behaviour_color(Behaviour::Free))
            .expect("a green cell");
        assert!(x > 5);
    }

    #[test]
    fn many_robots_show_the_distribution_and_worst_pairs_instead_of_a_matrix() {
        let app = synthetic(64);
        let (text, _) = screen(&app, 160, 40);
        assert!(text.contains("2016 pairs"), "{text}");
        assert!(
            text.contains("closest:") && text.contains("farthest:"),
            "{text}"
        );
    }

    #[test]
    fn issue_26_at_80_by_24_sixteen_robots_get_one_whole_panel_at_a_time() {
        let mut app = synthetic(16);
        let (table, _) = screen(&app, 80, 24);
        // Every robot's row, and the key that switches panels.
        for id in 1..=16 {
            assert!(
                table
                    .lines()
                    .any(|l| l.trim_start().starts_with(&format!("│{id} "))
                        || l.contains(&format!("│{id:<4}"))),
                "robot {id} missing:\n{table}"
            );
        }
        assert!(table.contains("Tab panel"), "{table}");
        app.handle_key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Tab,
        ));
        let (plot, _) = screen(&app, 80, 24);
        let rows = plot.lines().filter(|l| l.contains('│')).count();
        assert!(plot.contains("relative to the swarm centre"), "{plot}");
        assert!(rows >= 15, "the plot has {rows} rows:\n{plot}");
        app.handle_key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Tab,
        ));
        let (pairs, _) = screen(&app, 80, 24);
        assert!(pairs.contains("order"), "{pairs}");
        // The matrix's last column is there.
        assert!(
            pairs.lines().any(|l| l.contains(" 15  16")),
            "the matrix is cut:\n{pairs}"
        );
        // A terminal with room for everything shows everything.
        let (all, _) = screen(&app, 160, 45);
        assert!(
            all.contains("relative to the swarm centre") && all.contains("order"),
            "{all}"
        );
        assert!(!all.contains("Tab panel"), "{all}");
    }

    #[test]
    fn a_tiny_terminal_does_not_panic() {
        let app = synthetic(16);
        for (w, h) in [(1, 1), (20, 5), (80, 10)] {
            screen(&app, w, h);
        }
    }

    #[test]
    fn the_relative_view_draws_the_band_circles_around_the_selected_robot() {
        let mut app = synthetic(4);
        app.view = crate::app::View::Relative;
        app.selected = swarm_common::model::id::RobotId::from_index(2);
        let (text, buf) = screen(&app, 160, 40);
        assert!(text.contains("relative to robot 3"), "{text}");
        // The two grey circles are named, and each robot is labelled in its own colour.
        assert!(text.contains("r_rep") && text.contains("r_att"), "{text}");
        for id in swarm_common::model::id::RobotId::all(4) {
            let (r, g, b) = swarm_common::run::palette::robot(id);
            let labelled = (0..40u16).any(|y| {
                (104..160u16).any(|x| {
                    buf[(x, y)].symbol() == id.to_string() && buf[(x, y)].fg == Color::Rgb(r, g, b)
                })
            });
            assert!(labelled, "robot {id} unlabelled:\n{text}");
        }
    }
}
