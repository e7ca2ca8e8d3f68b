//! The monitor's state and its key handling, as pure state changes (no terminal, no I/O), so
//! every key can be tested on its own.

use std::collections::VecDeque;

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Model;
use swarm_common::run::event::EventKind;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Announcement, EventMsg, PoseMsg, Roster, RunState, StatusMsg, TickMsg};

/// Frames of positions kept for the trails.
pub const TRAIL_FRAMES: usize = 120;

/// What the monitor knows of the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorldState {
    /// No world has announced a run on this name.
    NoWorld,
    /// The world waits for its agents.
    Waiting,
    /// Ticking.
    Running,
    /// Paused.
    Paused,
    /// The run ended.
    Finished,
    /// The world's process is gone.
    Gone,
    /// On a far host: the link to the world's host is down (its bridge is reconnecting).
    LinkDown,
}

impl WorldState {
    /// Label for the header.
    pub fn label(self) -> &'static str {
        match self {
            Self::NoWorld => "no world yet",
            Self::Waiting => "waiting for agents",
            Self::Running => "running",
            Self::Paused => "paused",
            Self::Finished => "finished",
            Self::Gone => "gone",
            Self::LinkDown => "link to the world's host down",
        }
    }

    /// From the world's status.
    pub fn from_run_state(state: RunState) -> Self {
        match state {
            RunState::Waiting => Self::Waiting,
            RunState::Running => Self::Running,
            RunState::Paused => Self::Paused,
            RunState::Finished => Self::Finished,
            RunState::LinkDown => Self::LinkDown,
        }
    }

    /// Whether a world is attached and can be controlled.
    pub fn is_live(self) -> bool {
        matches!(self, Self::Waiting | Self::Running | Self::Paused)
    }
}

/// Which plot is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// All robots relative to the swarm centre, with the `r_conv` circle (Fig. 4.3).
    Swarm,
    /// The others relative to the selected robot, with `r_rep` and `r_att` (Fig. 4.2).
    Relative,
}

/// The panel a terminal too small for all of them shows (Tab switches).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Panel {
    /// The table of robots.
    Robots,
    /// The plot.
    Plot,
    /// The separations and the flocking line.
    Separations,
}

impl Panel {
    /// The one after this.
    #[must_use]
    pub fn next(self) -> Self {
        match self {
            Self::Robots => Self::Plot,
            Self::Plot => Self::Separations,
            Self::Separations => Self::Robots,
        }
    }
}

/// Table order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SortKey {
    /// Robot id.
    Id,
    /// Behaviour, then id.
    State,
    /// Nearest peer, closest first.
    Nearest,
    /// Behaviour switches, most first.
    Switches,
}

impl SortKey {
    fn next(self) -> Self {
        match self {
            Self::Id => Self::State,
            Self::State => Self::Nearest,
            Self::Nearest => Self::Switches,
            Self::Switches => Self::Id,
        }
    }

    /// Label for the table title.
    pub fn label(self) -> &'static str {
        match self {
            Self::Id => "id",
            Self::State => "state",
            Self::Nearest => "nearest",
            Self::Switches => "switches",
        }
    }
}

/// What the monitor asks of the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    /// Stop ticking.
    Pause,
    /// Tick again.
    Resume,
    /// Pace to this many ticks/s (0 = as fast as possible).
    SetRate(f64),
    /// End the run.
    Stop,
}

/// What a key press leads to, beyond the state change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Nothing more.
    None,
    /// Leave; the swarm keeps running.
    Quit,
    /// Stop the swarm, then leave.
    StopAndQuit,
    /// Send a request to the world.
    Send(Request),
}

/// The whole state of the monitor.
#[derive(Clone, Debug)]
pub struct App {
    /// The swarm watched.
    pub swarm: SwarmName,
    /// The run, once announced.
    pub announcement: Option<Announcement>,
    /// The world's latest status.
    pub status: Option<StatusMsg>,
    /// Status samples of this session whose state code is unknown, and so not shown.
    pub ignored_statuses: u64,
    /// What the world is doing.
    pub state: WorldState,
    /// Latest pose per robot.
    pub robots: IdVec<Option<PoseMsg>>,
    /// Recent frames of every robot's position, for the trails.
    pub history: VecDeque<IdVec<Option<(f64, f64)>>>,
    /// The selected robot.
    pub selected: RobotId,
    /// First table row shown.
    pub offset: usize,
    /// Plot shown.
    pub view: View,
    /// Table order.
    pub sort: SortKey,
    /// The one panel shown on a small terminal.
    pub panel: Panel,
    /// Help overlay shown.
    pub help: bool,
    /// The quit question is open.
    pub asking_quit: bool,
    /// Who took part in the latest tick.
    pub roster: Option<Roster>,
    /// Per robot: the tick it dropped out of the roster (evicted), while it is out.
    pub out_since: IdVec<Option<u64>>,
    /// Per robot: the tick it came back, once it rejoined.
    pub rejoined_at: IdVec<Option<u64>>,
    /// Per robot: why the world last took it out (died, hung, quarantined), from its events.
    pub out_why: IdVec<Option<EventKind>>,
    /// The run's latest event: tick, robot, what, detail.
    pub last_event: Option<(u64, RobotId, EventKind, String)>,
    /// The pace last asked for, until the world's status shows it: every key press acts on
    /// what the previous one asked, however fast they come.
    pub pending_rate: Option<f64>,
    /// Whether the swarm was last asked to pause (true) or resume, until the status shows it.
    pub pending_pause: Option<bool>,
}

/// A robot's liveness as the monitor sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Liveness {
    /// In the roster, answering.
    Alive,
    /// In the roster again since this tick.
    Rejoined(u64),
    /// Out of the roster (died, hung or quarantined) since this tick.
    OutSince(u64),
    /// Not heard from yet.
    Unknown,
}

impl App {
    /// A monitor of `swarm` that has seen nothing yet.
    pub fn new(swarm: &SwarmName) -> Self {
        Self {
            swarm: swarm.to_owned(),
            announcement: None,
            status: None,
            ignored_statuses: 0,
            state: WorldState::NoWorld,
            robots: IdVec::default(),
            history: VecDeque::new(),
            selected: RobotId::FIRST,
            offset: 0,
            view: View::Swarm,
            sort: SortKey::Id,
            panel: Panel::Robots,
            help: false,
            asking_quit: false,
            roster: None,
            out_since: IdVec::default(),
            rejoined_at: IdVec::default(),
            out_why: IdVec::default(),
            last_event: None,
            pending_rate: None,
            pending_pause: None,
        }
    }

    /// Takes a tick: who is in the roster.
    pub fn ingest_tick(&mut self, t: &TickMsg) {
        if self
            .announcement
            .as_ref()
            .is_none_or(|a| a.session != t.session)
        {
            return;
        }
        for id in RobotId::all(self.robots.len()) {
            let (was, is) = (
                self.roster.is_none_or(|r| r.contains(id)),
                t.roster.contains(id),
            );
            if was && !is {
                self.out_since[id] = Some(t.tick);
            } else if !was && is {
                self.out_since[id] = None;
                self.rejoined_at[id] = Some(t.tick);
            }
        }
        self.roster = Some(t.roster);
    }

    /// A robot's liveness.
    pub fn liveness(&self, id: RobotId) -> Liveness {
        match (
            self.out_since.get(id).copied().flatten(),
            self.rejoined_at.get(id).copied().flatten(),
        ) {
            (Some(t), _) => Liveness::OutSince(t),
            (None, Some(t)) => Liveness::Rejoined(t),
            (None, None) if self.robots.get(id).is_some_and(Option::is_some) => Liveness::Alive,
            _ => Liveness::Unknown,
        }
    }

    /// A new run was announced: forget the old one.
    pub fn attach(&mut self, a: Announcement) {
        let n = a.config.robots.len();
        self.robots = IdVec::filled(n, None);
        self.out_since = IdVec::filled(n, None);
        self.rejoined_at = IdVec::filled(n, None);
        self.out_why = IdVec::filled(n, None);
        self.last_event = None;
        self.roster = None;
        self.history.clear();
        self.selected = self.selected.min(RobotId::from_index(n.saturating_sub(1)));
        self.status = None;
        self.state = WorldState::Waiting;
        self.pending_rate = None;
        self.pending_pause = None;
        self.announcement = Some(a);
    }

    /// Takes one of the run's events: why a robot is out, and the header's last event.
    pub fn ingest_event(&mut self, e: &EventMsg) {
        let Some(a) = &self.announcement else { return };
        let (Ok(kind), Some(detail), Some(id)) = (e.event_kind(), e.detail(), RobotId::new(e.id))
        else {
            return;
        };
        if e.session != a.session || self.out_why.get(id).is_none() {
            return;
        }
        match kind {
            EventKind::Died | EventKind::Hung | EventKind::Quarantined => {
                self.out_why[id] = Some(kind);
            }
            EventKind::Rejoined | EventKind::Joined => self.out_why[id] = None,
            EventKind::Evicted => {}
        }
        self.last_event = Some((e.tick, id, kind, detail.to_owned()));
    }

    /// Takes a pose sample.
    pub fn ingest_pose(&mut self, p: &PoseMsg) {
        let Some(a) = &self.announcement else { return };
        if p.session != a.session {
            return;
        }
        if let Some(slot) = RobotId::new(p.id).and_then(|id| self.robots.get_mut(id))
            && slot.is_none_or(|old| p.step >= old.step)
        {
            *slot = Some(*p);
        }
    }

    /// Takes a status sample.
    pub fn ingest_status(&mut self, s: &StatusMsg) {
        if self
            .announcement
            .as_ref()
            .is_some_and(|a| a.session == s.session)
        {
            let Ok(state) = s.run_state() else {
                // Another release's state, or a forged sample: not a state to guess at.
                self.ignored_statuses += 1;
                return;
            };
            self.state = WorldState::from_run_state(state);
            if self.pending_rate == Some(s.rate_hz) {
                self.pending_rate = None;
            }
            if self.pending_pause == Some(self.state == WorldState::Paused) {
                self.pending_pause = None;
            }
            self.status = Some(*s);
        }
    }

    /// Records the current positions as one trail frame.
    pub fn push_frame(&mut self) {
        let frame = self.positions();
        if self.history.back() != Some(&frame) {
            self.history.push_back(frame);
            if self.history.len() > TRAIL_FRAMES {
                self.history.pop_front();
            }
        }
    }

    /// The model of the run, if one is announced.
    pub fn model(&self) -> Option<Model> {
        self.announcement.as_ref().map(|a| a.config.model)
    }

    /// The behaviour bands `(inner, outer)`: `r_rep`/`r_att`, or `r_d ∓ ε` for the pair model.
    pub fn bands(&self) -> (f64, f64) {
        self.announcement
            .as_ref()
            .map_or((0.0, 0.0), |a| a.config.bands())
    }

    /// Every robot's latest position, if seen.
    pub fn positions(&self) -> IdVec<Option<(f64, f64)>> {
        IdVec::from_fn(self.robots.len(), |id| self.robots[id].map(|p| (p.x, p.y)))
    }

    /// Row order of the table.
    pub fn order(&self) -> Vec<RobotId> {
        let mut idx: Vec<RobotId> = RobotId::all(self.robots.len()).collect();
        let key = |i: &RobotId| self.robots[*i];
        match self.sort {
            SortKey::Id => {}
            SortKey::State => idx.sort_by_key(|i| key(i).map_or(u8::MAX, |p| p.behaviour)),
            SortKey::Nearest => idx.sort_by(|a, b| {
                let n = |i: &RobotId| key(i).map_or(f64::INFINITY, |p| p.nearest);
                n(a).total_cmp(&n(b))
            }),
            SortKey::Switches => {
                idx.sort_by_key(|i| std::cmp::Reverse(key(i).map_or(0, |p| p.switches)));
            }
        }
        idx
    }

    /// Handles one key.
    pub fn handle_key(&mut self, key: KeyEvent) -> Action {
        if self.asking_quit {
            return match key.code {
                KeyCode::Char('y' | 's') => Action::StopAndQuit,
                KeyCode::Char('n' | 'l') => Action::Quit,
                _ => {
                    self.asking_quit = false;
                    Action::None
                }
            };
        }
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            // In a raw terminal Ctrl-C is a key, not a signal: it does what it does everywhere
            // else, stop the swarm (a script's Ctrl-C stops every process).
            _ if ctrl_c && self.state.is_live() => Action::StopAndQuit,
            _ if ctrl_c || key.code == KeyCode::Char('q') => {
                if self.state.is_live() {
                    self.asking_quit = true;
                    Action::None
                } else {
                    Action::Quit
                }
            }
            KeyCode::Char('?') | KeyCode::F(1) => {
                self.help = !self.help;
                Action::None
            }
            KeyCode::Esc => {
                self.help = false;
                Action::None
            }
            KeyCode::Char('v') => {
                self.view = match self.view {
                    View::Swarm => View::Relative,
                    View::Relative => View::Swarm,
                };
                Action::None
            }
            KeyCode::Char('s') => {
                self.sort = self.sort.next();
                Action::None
            }
            KeyCode::Tab => {
                self.panel = self.panel.next();
                Action::None
            }
            KeyCode::Down | KeyCode::Char('j') => {
                self.move_selection(1);
                Action::None
            }
            KeyCode::Up | KeyCode::Char('k') => {
                self.move_selection(-1);
                Action::None
            }
            KeyCode::PageDown => {
                self.move_selection(10);
                Action::None
            }
            KeyCode::PageUp => {
                self.move_selection(-10);
                Action::None
            }
            KeyCode::Char('p' | ' ') if self.state.is_live() => {
                let pause = !self
                    .pending_pause
                    .unwrap_or(self.state == WorldState::Paused);
                self.pending_pause = Some(pause);
                Action::Send(if pause {
                    Request::Pause
                } else {
                    Request::Resume
                })
            }
            KeyCode::Char('+' | '=') if self.state.is_live() => match self.requested_rate() {
                0.0 => Action::None,
                r if r * 2.0 > MAX_RATE => self.ask_rate(0.0),
                r => self.ask_rate(r * 2.0),
            },
            KeyCode::Char('-' | '_') if self.state.is_live() => match self.requested_rate() {
                0.0 => self.ask_rate(REAL_TIME_HZ),
                r => self.ask_rate((r / 2.0).max(MIN_RATE)),
            },
            _ => Action::None,
        }
    }

    /// The pace the next key acts on: the one last asked for, or the world's.
    fn requested_rate(&self) -> f64 {
        self.pending_rate.unwrap_or_else(|| self.rate())
    }

    fn ask_rate(&mut self, rate: f64) -> Action {
        self.pending_rate = Some(rate);
        Action::Send(Request::SetRate(rate))
    }

    /// The world's pace, ticks/s (0 = as fast as possible).
    pub fn rate(&self) -> f64 {
        self.status.map_or(0.0, |s| s.rate_hz)
    }

    fn move_selection(&mut self, by: isize) {
        let n = self.robots.len();
        if n == 0 {
            return;
        }
        let pos = self
            .order()
            .iter()
            .position(|&i| i == self.selected)
            .unwrap_or(0);
        let new = pos.saturating_add_signed(by).min(n - 1);
        self.selected = self.order()[new];
    }

    /// The selected robot's row in table order.
    pub fn selected_row(&self) -> usize {
        self.order()
            .iter()
            .position(|&i| i == self.selected)
            .unwrap_or(0)
    }

    /// BSRT percentages of a robot from its own counters, in the model's report order.
    pub fn bsrt(&self, p: &PoseMsg) -> Vec<(Behaviour, f64)> {
        let Some(model) = self.model() else {
            return Vec::new();
        };
        let total: u64 = p.bsrt.iter().sum();
        swarm_common::run::sim::model_behaviours(model)
            .iter()
            .map(|&b| {
                (
                    b,
                    if total == 0 {
                        0.0
                    } else {
                        100.0 * p.bsrt[b.index()] as f64 / total as f64
                    },
                )
            })
            .collect()
    }
}

/// The pace `-` picks when the world runs unpaced: real time at `T = 0.01 s`.
pub const REAL_TIME_HZ: f64 = 100.0;
/// Slowest pace.
pub const MIN_RATE: f64 = 0.25;
/// Above this `+` makes the world run unpaced.
pub const MAX_RATE: f64 = 50_000.0;

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::run::preset;
    use swarm_ipc::wire::Topology;

    fn key(c: char) -> KeyEvent {
        KeyEvent::from(KeyCode::Char(c))
    }

    fn attached(robots: usize) -> App {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.set_robot_count(robots).unwrap();
        let mut app = App::new(&"t".parse().unwrap());
        app.attach(Announcement {
            session: 1,
            replay: false,
            world_pid: 1,
            topology: Topology::Mesh,
            bounded: false,
            config: cfg,
            resume: None,
            checkpoint_every: 0,
        });
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Running.code(),
            ..StatusMsg::default()
        });
        app
    }

    #[test]
    fn q_asks_before_leaving_a_live_swarm_and_y_stops_it() {
        let mut app = attached(4);
        assert_eq!(app.handle_key(key('q')), Action::None);
        assert!(app.asking_quit);
        assert_eq!(app.handle_key(key('y')), Action::StopAndQuit);
        let mut app = attached(4);
        app.handle_key(key('q'));
        assert_eq!(app.handle_key(key('n')), Action::Quit);
        let mut app = attached(4);
        app.handle_key(key('q'));
        assert_eq!(app.handle_key(KeyEvent::from(KeyCode::Esc)), Action::None);
        assert!(!app.asking_quit);
    }

    #[test]
    fn q_leaves_at_once_without_a_live_world() {
        let mut app = App::new(&"t".parse().unwrap());
        assert_eq!(app.handle_key(key('q')), Action::Quit);
    }

    #[test]
    fn p_pauses_a_running_swarm_and_resumes_a_paused_one() {
        let mut app = attached(4);
        assert_eq!(app.handle_key(key('p')), Action::Send(Request::Pause));
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Paused.code(),
            ..StatusMsg::default()
        });
        assert_eq!(app.state, WorldState::Paused);
        assert_eq!(app.handle_key(key('p')), Action::Send(Request::Resume));
    }

    #[test]
    fn a_status_with_an_unknown_state_is_counted_not_guessed() {
        let mut app = attached(4);
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Paused.code(),
            ..StatusMsg::default()
        });
        app.ingest_status(&StatusMsg {
            session: 1,
            state: 77,
            ..StatusMsg::default()
        });
        assert_eq!(app.state, WorldState::Paused);
        assert_eq!(app.ignored_statuses, 1);
    }

    #[test]
    fn a_far_hosts_link_down_is_shown_and_takes_no_controls() {
        let mut app = attached(4);
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::LinkDown.code(),
            ..StatusMsg::default()
        });
        assert_eq!(app.state, WorldState::LinkDown);
        assert_eq!(app.state.label(), "link to the world's host down");
        // Nothing would reach the world: a pause is not offered, and q leaves at once.
        assert_eq!(app.handle_key(key('p')), Action::None);
        assert_eq!(app.handle_key(key('q')), Action::Quit);
    }

    #[test]
    fn plus_and_minus_double_and_halve_the_pace() {
        let mut app = attached(4);
        assert_eq!(
            app.handle_key(key('+')),
            Action::None,
            "unpaced is already the fastest"
        );
        assert_eq!(
            app.handle_key(key('-')),
            Action::Send(Request::SetRate(REAL_TIME_HZ))
        );
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Running.code(),
            rate_hz: 100.0,
            ..StatusMsg::default()
        });
        assert_eq!(
            app.handle_key(key('+')),
            Action::Send(Request::SetRate(200.0))
        );
        // The next key acts on what was asked, not on the status that has not caught up.
        assert_eq!(
            app.handle_key(key('-')),
            Action::Send(Request::SetRate(100.0))
        );
    }

    #[test]
    fn issue_12_every_key_press_is_one_action_however_fast_they_come() {
        let mut app = attached(4);
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Running.code(),
            rate_hz: 100.0,
            ..StatusMsg::default()
        });
        let asked: Vec<Action> = (0..3).map(|_| app.handle_key(key('-'))).collect();
        assert_eq!(
            asked,
            [50.0, 25.0, 12.5].map(|r| Action::Send(Request::SetRate(r)))
        );
        let asked: Vec<Action> = (0..3).map(|_| app.handle_key(key('+'))).collect();
        assert_eq!(
            asked,
            [25.0, 50.0, 100.0].map(|r| Action::Send(Request::SetRate(r)))
        );
        assert_eq!(app.handle_key(key('p')), Action::Send(Request::Pause));
        assert_eq!(app.handle_key(key('p')), Action::Send(Request::Resume));
        // Once the world reports what was asked, its status is the truth again.
        app.ingest_status(&StatusMsg {
            session: 1,
            state: RunState::Running.code(),
            rate_hz: 100.0,
            ..StatusMsg::default()
        });
        assert_eq!(app.pending_rate, None);
        assert_eq!(app.pending_pause, None);
    }

    #[test]
    fn issue_12_ctrl_c_stops_a_live_swarm_and_leaves_a_dead_one() {
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        let mut app = attached(4);
        app.state = WorldState::Running;
        assert_eq!(app.handle_key(ctrl_c), Action::StopAndQuit);
        app.state = WorldState::Gone;
        assert_eq!(app.handle_key(ctrl_c), Action::Quit);
    }

    #[test]
    fn arrows_move_the_selection_within_bounds_and_v_toggles_the_view() {
        let mut app = attached(3);
        app.handle_key(KeyEvent::from(KeyCode::Up));
        assert_eq!(app.selected, RobotId::from_index(0));
        for _ in 0..5 {
            app.handle_key(KeyEvent::from(KeyCode::Down));
        }
        assert_eq!(app.selected, RobotId::from_index(2));
        app.handle_key(key('v'));
        assert_eq!(app.view, View::Relative);
        app.handle_key(key('v'));
        assert_eq!(app.view, View::Swarm);
    }

    #[test]
    fn samples_of_another_session_are_ignored() {
        let mut app = attached(2);
        app.ingest_pose(&PoseMsg {
            session: 2,
            id: 1,
            step: 5,
            ..PoseMsg::default()
        });
        assert!(app.robots[RobotId::FIRST].is_none());
        app.ingest_pose(&PoseMsg {
            session: 1,
            id: 1,
            step: 5,
            ..PoseMsg::default()
        });
        app.ingest_pose(&PoseMsg {
            session: 1,
            id: 1,
            step: 4,
            ..PoseMsg::default()
        });
        assert_eq!(app.robots[RobotId::FIRST].unwrap().step, 5);
        app.ingest_pose(&PoseMsg {
            session: 1,
            id: 9,
            step: 5,
            ..PoseMsg::default()
        });
    }

    #[test]
    fn a_robot_that_leaves_the_roster_and_comes_back_is_shown_so() {
        let mut app = attached(3);
        app.ingest_pose(&PoseMsg {
            session: 1,
            id: 2,
            step: 1,
            ..PoseMsg::default()
        });
        assert_eq!(app.liveness(RobotId::from_index(1)), Liveness::Alive);
        let mut r = Roster::full(3);
        r.remove(RobotId::new(2).unwrap());
        app.ingest_tick(&TickMsg {
            session: 1,
            tick: 40,
            roster: r,
            ..TickMsg::default()
        });
        assert_eq!(app.liveness(RobotId::from_index(1)), Liveness::OutSince(40));
        app.ingest_tick(&TickMsg {
            session: 1,
            tick: 90,
            roster: Roster::full(3),
            ..TickMsg::default()
        });
        assert_eq!(app.liveness(RobotId::from_index(1)), Liveness::Rejoined(90));
    }

    #[test]
    fn sorting_by_switches_puts_the_chattering_robot_first() {
        let mut app = attached(3);
        for (id, sw) in [(1, 2), (2, 9), (3, 5)] {
            app.ingest_pose(&PoseMsg {
                session: 1,
                id,
                step: 1,
                switches: sw,
                ..PoseMsg::default()
            });
        }
        app.handle_key(key('s'));
        app.handle_key(key('s'));
        app.handle_key(key('s'));
        assert_eq!(app.sort, SortKey::Switches);
        assert_eq!(app.order(), [1, 2, 0].map(RobotId::from_index));
    }
}
