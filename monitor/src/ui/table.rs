//! The table of robots: state in colour, pose, command, live BSRT, peers, switches, liveness.
//! Every column is as wide as its widest value, so no number is ever cut; when the terminal is
//! too narrow for all of them, whole columns go, least useful first, and the ones that stay
//! spread over the width there is.

use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::widgets::{Block, Cell, Row, Table, TableState};

use super::behaviour_color;
use crate::app::{App, Liveness};

/// Column names with their units, in display order.
const HEADERS: [&str; COLUMNS] = [
    "id", "pid", "state", "law", "x m", "y m", "θ rad", "v m/s", "ω rad/s", "BSRT %", "near m",
    "far m", "sw", "live",
];

/// The least width of each column: as wide as the values it shows in a usual run (a state's
/// longest name, a coordinate of four digits, a BSRT of three 100s), so that a column keeps its
/// width when a robot changes state or moves; only a value wider than this widens it.
const FLOORS: [u16; COLUMNS] = [4, 7, 11, 8, 8, 8, 6, 6, 7, 11, 6, 6, 5, 16];

/// How many columns.
const COLUMNS: usize = 14;

/// The order in which columns are dropped when the table does not fit (index into
/// [`HEADERS`]): the process id first, then the law (the same for every robot of most
/// swarms), the robot id and its state never.
const DROP_ORDER: [usize; COLUMNS - 2] = [1, 3, 6, 8, 7, 11, 12, 5, 4, 13, 10, 9];

/// One robot's cells as text, with the style of each.
fn cells(app: &App, id: swarm_common::model::id::RobotId, tick: u64) -> Vec<(String, Style)> {
    let plain = |s: String| (s, Style::default());
    let Some(p) = app.robots[id] else {
        let mut row = vec![
            plain(id.to_string()),
            plain("-".into()),
            plain("not seen".into()),
        ];
        row.resize(HEADERS.len(), plain(String::new()));
        return row;
    };
    let b = p.behaviour();
    let bsrt: Vec<String> = app
        .bsrt(&p)
        .iter()
        .map(|(_, v)| format!("{v:.0}"))
        .collect();
    let live = match app.liveness(id) {
        // Why, when the world said (its events); out of the roster in any case.
        Liveness::OutSince(t) => match app.out_why.get(id).copied().flatten() {
            Some(why) => format!("{} since {t}", why.name()),
            None => format!("out since {t}"),
        },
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
    let (r, g, bl) = swarm_common::run::palette::robot(id);
    vec![
        // The robot's own colour, as in every figure.
        (
            id.to_string(),
            Style::default().fg(ratatui::style::Color::Rgb(r, g, bl)),
        ),
        // A replay speaks for robots that have no process.
        plain(if p.pid == 0 {
            "-".to_owned()
        } else {
            p.pid.to_string()
        }),
        (b.name().to_owned(), Style::default().fg(behaviour_color(b))),
        // As the robot's agent says it: a robot with a program of its own runs its own law.
        plain(match p.law_name() {
            name if name.is_empty() => "-".to_owned(),
            // Whatever a sender put there, never a control character to the terminal.
            name => name
                .chars()
                .map(|c| if c.is_control() { '?' } else { c })
                .collect(),
        }),
        plain(format!("{:.2}", p.x)),
        plain(format!("{:.2}", p.y)),
        plain(format!("{:.1}", p.theta)),
        plain(format!("{:.1}", p.v)),
        plain(format!("{:.1}", p.omega)),
        plain(bsrt.join("/")),
        plain(sep(p.nearest)),
        plain(sep(p.farthest)),
        plain(p.switches.to_string()),
        plain(live),
    ]
}

/// The columns to show in `width` cells and the width of each: every column its widest value,
/// dropping whole columns in [`DROP_ORDER`] until the rest fit (one cell between columns).
pub fn fit_columns(needs: &[u16; COLUMNS], width: u16) -> Vec<usize> {
    let mut shown: Vec<usize> = (0..HEADERS.len()).collect();
    let total = |shown: &[usize]| -> u32 {
        shown.iter().map(|&c| u32::from(needs[c])).sum::<u32>()
            + u32::try_from(shown.len().saturating_sub(1)).unwrap_or(u32::MAX)
    };
    for &drop in &DROP_ORDER {
        if total(&shown) <= u32::from(width) {
            break;
        }
        shown.retain(|&c| c != drop);
    }
    shown
}

/// Draws the table into `area`, keeping the selected robot in view.
pub fn robot_table(frame: &mut Frame, app: &App, area: Rect) {
    let tick = app.status.map_or(0, |s| s.tick);
    let order = app.order();
    let rows: Vec<Vec<(String, Style)>> = order.iter().map(|&id| cells(app, id, tick)).collect();
    let mut needs = [0u16; COLUMNS];
    for (c, h) in HEADERS.iter().enumerate() {
        let widest = rows
            .iter()
            .map(|r| r[c].0.chars().count())
            .max()
            .unwrap_or(0);
        needs[c] = u16::try_from(widest.max(h.chars().count()))
            .unwrap_or(u16::MAX)
            .max(FLOORS[c]);
    }
    let shown = fit_columns(&needs, area.width.saturating_sub(2));
    let header = Row::new(shown.iter().map(|&c| HEADERS[c]))
        .style(Style::default().add_modifier(Modifier::BOLD));
    let body = rows.into_iter().map(|r| {
        Row::new(
            shown
                .iter()
                .map(|&c| Cell::from(r[c].0.clone()).style(r[c].1))
                .collect::<Vec<_>>(),
        )
    });
    let widths: Vec<Constraint> = shown
        .iter()
        .map(|&c| Constraint::Length(needs[c]))
        .collect();
    let legend = app
        .model()
        .map(|m| {
            swarm_common::run::sim::model_behaviours(m)
                .iter()
                .map(|b| &b.name()[..3])
                .collect::<Vec<_>>()
                .join("/")
        })
        .unwrap_or_default();
    let title = format!(" robots (sorted by {}; BSRT {legend}) ", app.sort.label());
    let table = Table::new(body, widths)
        .header(header)
        // Columns stay where they are: the slack goes to the right, not between them.
        .flex(Flex::Start)
        .block(Block::bordered().title(title))
        .row_highlight_style(Style::default().add_modifier(Modifier::REVERSED));
    let mut state = TableState::default().with_selected(Some(app.selected_row()));
    frame.render_stateful_widget(table, area, &mut state);
}

#[cfg(test)]
mod tests {
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    use super::*;

    fn screen(app: &App, width: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(width, 12)).unwrap();
        t.draw(|f| robot_table(f, app, f.area())).unwrap();
        let buf = t.backend().buffer();
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol().to_owned())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn issue_12_columns_fit_their_values_or_go_whole() {
        let app = crate::testing::synthetic(4);
        for width in [60u16, 80, 120, 200] {
            let text = screen(&app, width);
            for id in swarm_common::model::id::RobotId::all(4) {
                let p = app.robots[id].unwrap();
                let x = format!("{:.2}", p.x);
                let bsrt: Vec<String> = app
                    .bsrt(&p)
                    .iter()
                    .map(|(_, v)| format!("{v:.0}"))
                    .collect();
                // A column is either shown whole or not at all.
                if text.contains(" x ") || width >= 80 {
                    assert!(text.contains(&x), "{width} cols: x {x} cut:\n{text}");
                }
                assert!(
                    text.contains(&bsrt.join("/")),
                    "{width} cols: BSRT {} cut:\n{text}",
                    bsrt.join("/")
                );
            }
        }
        // The narrowest loses the pid column, the widest keeps every column.
        assert!(!screen(&app, 60).contains("pid"));
        let wide = screen(&app, 200);
        for h in HEADERS {
            assert!(wide.contains(h), "{h} missing at 200 columns");
        }
    }

    #[test]
    fn issue_26_a_robot_out_of_the_roster_says_why_when_the_world_said() {
        use swarm_common::model::id::RobotId;
        use swarm_common::run::event::{Event, EventKind};
        use swarm_ipc::wire::{EventMsg, Roster, TickMsg};
        let mut app = crate::testing::synthetic(4);
        let (two, three) = (RobotId::from_index(1), RobotId::from_index(2));
        let mut roster = Roster::full(4);
        roster.remove(two);
        roster.remove(three);
        app.ingest_tick(&TickMsg {
            session: 7,
            tick: 200,
            roster,
            ..TickMsg::default()
        });
        let event = |session, id, kind| {
            EventMsg::new(
                session,
                &Event {
                    tick: 199,
                    id,
                    kind,
                    detail: "no answer for 0.30 s".into(),
                },
            )
        };
        // Robot 3 hung, as the world says; robot 2's event is of another run.
        app.ingest_event(&event(7, three, EventKind::Hung));
        app.ingest_event(&event(8, two, EventKind::Died));
        let text = screen(&app, 150);
        assert!(text.contains("hung since 200"), "{text}");
        assert!(text.contains("out since 200"), "{text}");
        assert!(!text.contains("died"), "{text}");
        assert_eq!(
            app.last_event,
            Some((199, three, EventKind::Hung, "no answer for 0.30 s".into()))
        );
        // Back in, it is no longer out for that reason.
        app.ingest_event(&event(7, three, EventKind::Rejoined));
        assert_eq!(app.out_why[three], None);
    }

    #[test]
    fn issue_26_columns_keep_their_place_when_a_robot_changes_state() {
        let mut app = crate::testing::synthetic(4);
        let at = |text: &str| {
            text.lines()
                .nth(1)
                .map(|l| l.find("BSRT"))
                .unwrap_or_default()
        };
        let before = screen(&app, 150);
        let one = swarm_common::model::id::RobotId::FIRST;
        if let Some(p) = app.robots[one].as_mut() {
            // From a short state name to a long one, and a pose a digit wider.
            p.behaviour =
                u8::try_from(swarm_common::model::state::Behaviour::Attraction.index()).unwrap();
            p.x = -123.456;
        }
        let after = screen(&app, 150);
        assert_eq!(at(&before), at(&after), "{before}\n{after}");
        assert!(
            after.contains("v m/s") && after.contains("near m"),
            "{after}"
        );
    }

    #[test]
    fn dropping_goes_in_order_and_keeps_the_id_and_state() {
        let needs = [3, 7, 10, 5, 7, 7, 5, 5, 5, 9, 5, 5, 4, 11];
        assert_eq!(fit_columns(&needs, 500).len(), COLUMNS);
        let few = fit_columns(&needs, 20);
        assert!(few.contains(&0) && few.contains(&2), "{few:?}");
        let narrow = fit_columns(&needs, 85);
        assert!(!narrow.contains(&1) && !narrow.contains(&3), "{narrow:?}");
    }

    #[test]
    fn issue_27_each_robot_s_law_is_shown_as_its_agent_says_it() {
        let mut app = crate::testing::synthetic(4);
        let two = swarm_common::model::id::RobotId::new(2).unwrap();
        if let Some(p) = app.robots[two].as_mut() {
            p.law = swarm_ipc::wire::PoseMsg::law_field("boids\u{1b}[2J");
        }
        let text = screen(&app, 200);
        assert!(text.contains("boids?[2J"), "{text}");
        assert!(!text.contains('\u{1b}'));
    }
}
