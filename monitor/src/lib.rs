//! `swarm-monitor`: a terminal view of a running swarm — the world's state, every robot's
//! behaviour, pose and live BSRT, the separations and a plot — that attaches and detaches at any
//! time. It is *passive*: it reads the swarm's samples without ever making the swarm wait, and
//! its only writes are the pause, pace and stop requests a user makes.
//!
//! ```no_run
//! # fn main() -> anyhow::Result<()> {
//! let outcome = swarm_monitor::run(&swarm_monitor::MonitorArgs { swarm: "demo".parse()?, fps: 20, domain: None })?;
//! # let _ = outcome;
//! # Ok(())
//! # }
//! ```

pub mod app;
pub mod source;
pub mod testing;
pub mod ui;

use std::io::IsTerminal as _;
use std::time::{Duration, Instant};

use clap::Parser;
use ratatui::crossterm::event::{self, Event, KeyEventKind};

use app::{Action, App, Request};
use source::Source;
use swarm_ipc::wire::service_names::SwarmName;

/// Exit code when the user left the swarm running (0 when it was stopped or there was none).
pub const EXIT_LEFT_RUNNING: u8 = 10;

/// `swarm-monitor`: watch a swarm.
#[derive(Debug, Clone, Parser)]
#[command(name = "swarm-monitor", version, about, long_about = None, after_help =
    "Keys: q quit, arrows select, v view, s sort, p pause, +/- pace, ? help.\n\
     Exit codes: 0 quit (the swarm was stopped, or there was none), 10 quit leaving the swarm running, \
     1 runtime failure, 2 bad usage.")]
pub struct MonitorArgs {
    /// The swarm to watch.
    #[arg(long, value_name = "NAME", default_value = "swarm", env = "SWARM_NAME")]
    pub swarm: SwarmName,
    /// The shared-memory domain of the swarm (default: the host's single domain).
    #[arg(long, value_name = "NAME", env = "SWARM_DOMAIN")]
    pub domain: Option<String>,
    /// Frames per second at most.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=60))]
    pub fps: u32,
}

/// How the user left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Quit; the swarm (if any) was asked to stop.
    Stopped,
    /// Quit leaving the swarm running.
    LeftRunning,
}

/// What leaving by `q` means: the swarm was stopped or there was none, or it is left running.
fn quit(app: &App) -> Outcome {
    if app.state.is_live() {
        Outcome::LeftRunning
    } else {
        Outcome::Stopped
    }
}

/// What the terminal has for the monitor.
enum Input {
    /// Nothing within the wait.
    None,
    /// Bytes to read.
    Ready,
    /// The terminal is gone (its window closed, its tmux session killed).
    HungUp,
}

/// Waits up to `wait` for the terminal's input. The wait is the monitor's own, not crossterm's:
/// crossterm 0.29 reads a terminal that hung up again and again without end (a read of 0 bytes
/// is not the end to it), and a monitor whose tmux session was killed spun there at full CPU
/// for good, its node never dropped.
fn terminal_input(wait: Duration) -> Input {
    use rustix::event::{PollFd, PollFlags, Timespec};
    let stdin = std::io::stdin();
    let mut fds = [PollFd::new(&stdin, PollFlags::IN)];
    let timeout = Timespec::try_from(wait).unwrap_or(Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    });
    match rustix::event::poll(&mut fds, Some(&timeout)) {
        // Nothing within the wait, or a signal (the loop looks at the stop flag).
        Ok(0) | Err(rustix::io::Errno::INTR) => Input::None,
        Ok(_) => {
            let seen = fds[0].revents();
            if seen.intersects(PollFlags::HUP | PollFlags::ERR | PollFlags::NVAL) {
                Input::HungUp
            } else {
                Input::Ready
            }
        }
        Err(_) => Input::HungUp,
    }
}

/// Runs the monitor in the terminal until the user quits.
pub fn run(args: &MonitorArgs) -> anyhow::Result<Outcome> {
    let mut source = Source::new(&args.swarm)?;
    let mut app = App::new(&args.swarm);
    let frame = Duration::from_secs_f64(1.0 / f64::from(args.fps));
    // ratatui::init restores the terminal on panic too; a crash on a damaged segment puts back
    // what is kept here.
    swarm_ipc::crash::keep_terminal();
    // A closed terminal (SIGHUP) or a `kill` ends the monitor as `q` does, so that its node goes
    // with it: one killed by its tmux session left the swarm's files behind. In the raw
    // terminal Ctrl-C is a key, not SIGINT.
    let stop = swarm_ipc::node::StopFlag::on_signals()?;
    let mut terminal = ratatui::init();
    let result = (|| -> anyhow::Result<Outcome> {
        loop {
            if stop.is_raised() {
                return Ok(quit(&app));
            }
            let started = Instant::now();
            source.poll(&mut app);
            app.push_frame();
            terminal.draw(|f| ui::draw(f, &app))?;
            // Keys are read until the frame is due: the frame rate is bounded, input is not.
            // After an event crossterm may hold more from the same read, which the terminal no
            // longer shows: it is asked first.
            let mut held = false;
            while let Some(wait) = frame.checked_sub(started.elapsed()) {
                match terminal_input(if held { Duration::ZERO } else { wait }) {
                    Input::HungUp => return Ok(quit(&app)),
                    Input::None if !held => break,
                    Input::None | Input::Ready => {}
                }
                held = event::poll(Duration::ZERO)?;
                if !held {
                    continue;
                }
                match event::read()? {
                    Event::Key(k) if k.kind != KeyEventKind::Release => match app.handle_key(k) {
                        Action::None => {}
                        Action::Quit => return Ok(quit(&app)),
                        Action::StopAndQuit => {
                            source.send(Request::Stop);
                            return Ok(Outcome::Stopped);
                        }
                        Action::Send(r) => source.send(r),
                    },
                    // A resize is drawn by the next frame.
                    _ => {}
                }
            }
        }
    })();
    // With the terminal gone every write to it fails, and ratatui reports that (restoring the
    // terminal, showing the cursor as the `Terminal` drops) with `eprintln!`, which panics on a
    // failed write; a panic in ratatui's panic hook then aborts, the node left behind. So what
    // is written goes nowhere instead.
    if matches!(terminal_input(Duration::ZERO), Input::HungUp)
        && let Ok(null) = std::fs::OpenOptions::new().write(true).open("/dev/null")
    {
        let _ = rustix::stdio::dup2_stdout(&null);
        let _ = rustix::stdio::dup2_stderr(&null);
    }
    let _ = ratatui::try_restore();
    result
}

/// The whole `swarm-monitor` program.
pub fn main_entry() -> std::process::ExitCode {
    const ME: &str = "swarm-monitor";
    let args: MonitorArgs = match swarm_entry::parse(ME) {
        Ok(a) => a,
        Err(code) => return code,
    };
    if let Err(e) = swarm_ipc::domain::select(args.domain.as_deref()) {
        return swarm_entry::fail(ME, &e.to_string(), swarm_entry::USAGE);
    }
    if !(std::io::stdout().is_terminal() && std::io::stdin().is_terminal()) {
        return swarm_entry::fail(
            ME,
            "needs a terminal (its input or output is not one); without one, start the swarm with `scripts/run-swarm.sh --no-monitor` or `swarm-world run … --progress`",
            swarm_entry::USAGE,
        );
    }
    swarm_ipc::start(ME);
    match run(&args) {
        Ok(Outcome::Stopped) => std::process::ExitCode::SUCCESS,
        Ok(Outcome::LeftRunning) => std::process::ExitCode::from(EXIT_LEFT_RUNNING),
        Err(e) => swarm_entry::fail(ME, &format!("{e:#}"), swarm_entry::FAILURE),
    }
}
