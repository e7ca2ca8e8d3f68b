//! `swarm-foxglove`: a running swarm in Foxglove (or Lichtblick), live over the Foxglove
//! WebSocket protocol (subprotocol `foxglove.sdk.v1`), and the same scene in an MCAP export.
//!
//! The server attaches to a swarm like the monitor, at any time, and never makes it wait. It
//! serves:
//!
//! | topic | type | what |
//! |---|---|---|
//! | `/swarm/scene` | `foxglove.SceneUpdate` | an arrow per robot coloured by behaviour, its id, a trail, the selected robot's `r_rep`/`r_att` circles |
//! | `/tf` | `foxglove.FrameTransforms` | `world` → `robot_<id>` per tick |
//! | `/swarm/poses` | `foxglove.PosesInFrame` | every robot's pose in `world` |
//! | `/swarm/metrics` | JSON | per robot and per swarm, every tick up to `--metrics-hz` (see [`metrics::Metrics`]) |
//! | `/swarm/events` | `foxglove.Log` | the world's events as it logs them (joined, died, hung, evicted, rejoined, quarantined, with their detail), hosts lost, the run's state; where the world's events do not come (a far host, a replay), what the ticks show: joins, robots that left the roster, rejoins |
//! | `/swarm/status` | JSON | the world's state, pace, session |
//!
//! A viewer pauses, resumes and paces the run by the parameters `paused` and `pace_hz`, and
//! picks the robot whose circles are drawn by `selected_robot`; the requests take the
//! monitor's path to the world, which checks them.
//!
//! It runs nicer than the swarm (nice 10) and wakes every 10 ms, so that on a machine the swarm
//! keeps busy the scheduler gives the agents their cores first.
//!
//! This is the one crate of the workspace that names `foxglove`.

pub mod export;
pub mod live;
pub mod metrics;
mod replay;
pub mod scene;
pub mod tracker;

use std::net::SocketAddr;

/// The SDK, for programs that read what the server sends (the tests decode with its types).
pub use foxglove;

use clap::Parser;
use swarm_ipc::wire::service_names::SwarmName;

/// The topics served and exported.
pub mod topics {
    /// `foxglove.SceneUpdate`.
    pub const SCENE: &str = "/swarm/scene";
    /// `foxglove.FrameTransforms`: the topic Foxglove's 3D panel reads transforms from.
    pub const TF: &str = "/tf";
    /// `foxglove.PosesInFrame`.
    pub const POSES: &str = "/swarm/poses";
    /// JSON metrics.
    pub const METRICS: &str = "/swarm/metrics";
    /// `foxglove.Log` events.
    pub const EVENTS: &str = "/swarm/events";
    /// JSON status.
    pub const STATUS: &str = "/swarm/status";
}

/// Where the server listens: an IP address and a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Listen(pub SocketAddr);

impl Listen {
    /// The host as text and the port.
    pub fn host_port(&self) -> (String, u16) {
        (self.0.ip().to_string(), self.0.port())
    }
}

impl std::fmt::Display for Listen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::str::FromStr for Listen {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        s.parse::<SocketAddr>().map(Self).map_err(|_| {
            format!("'{s}' is not an IP address and port (like 127.0.0.1:8765; port 0 picks one)")
        })
    }
}

/// `swarm-foxglove`: serve a swarm to Foxglove.
#[derive(Clone, Debug, Parser)]
#[command(
    name = "swarm-foxglove",
    version,
    about = "Serves a running swarm to Foxglove over its WebSocket protocol",
    after_help = "In Foxglove: Open connection → Foxglove WebSocket → ws://127.0.0.1:8765, then add a 3D panel \
(topics /swarm/scene and /tf), a Plot of /swarm/metrics.order_parameter, and a Log panel of /swarm/events.\n\
Anyone who reaches the port can pause and pace the swarm: --listen beyond loopback needs --allow-remote.\n\
Exit codes: 0 stopped by a signal, 1 runtime failure, 2 bad usage."
)]
pub struct ServeArgs {
    /// The swarm to serve.
    #[arg(long, value_name = "NAME", default_value = "swarm", env = "SWARM_NAME")]
    pub swarm: SwarmName,
    /// The shared-memory domain of the swarm (default: the host's single domain).
    #[arg(long, value_name = "NAME", env = "SWARM_DOMAIN")]
    pub domain: Option<String>,
    /// Where viewers connect.
    #[arg(long, value_name = "IP:PORT", default_value = "127.0.0.1:8765")]
    pub listen: Listen,
    /// Listen on an address other than loopback (every host that reaches it can pause the
    /// swarm).
    #[arg(long)]
    pub allow_remote: bool,
    /// Scenes per second at most.
    #[arg(long, value_name = "HZ", default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    pub scene_hz: u32,
    /// Metrics messages per second at most: every tick of a run paced up to this, a sample of
    /// the ticks of a faster one (each costs the server tens of microseconds of a core the
    /// swarm may need).
    #[arg(long, value_name = "HZ", default_value_t = 250, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub metrics_hz: u32,
    /// Trail length, points per robot, one per scene (0: no trails).
    #[arg(long, value_name = "POINTS", default_value_t = 120, value_parser = clap::value_parser!(u32).range(0..=10_000))]
    pub trail_points: u32,
    /// The robot whose `r_rep`/`r_att` circles are drawn at first (the `selected_robot`
    /// parameter changes it).
    #[arg(long, value_name = "ID")]
    pub selected: Option<u32>,
    /// Serve a record instead of a live swarm: `swarm-world replay` plays it on a swarm name
    /// of its own (`--swarm`, else `replay-<pid>`), paused and paced from the viewer.
    #[arg(long, value_name = "RECORD")]
    pub replay: Option<std::path::PathBuf>,
    /// With `--replay`: steps per second at first (100 = real time at T = 0.01 s).
    #[arg(long, value_name = "HZ", requires = "replay", default_value_t = 100.0)]
    pub rate: f64,
}

/// The whole `swarm-foxglove` program.
pub fn main_entry() -> std::process::ExitCode {
    const ME: &str = "swarm-foxglove";
    let mut args: ServeArgs = match swarm_entry::parse(ME) {
        Ok(a) => a,
        Err(code) => return code,
    };
    if args.replay.is_some()
        && std::env::var_os("SWARM_NAME").is_none()
        && args.swarm.as_str() == "swarm"
    {
        // A replay's own name: never the live swarm's, never another replay's.
        args.swarm = SwarmName::new(&format!("replay-{}", std::process::id()))
            .expect("a replay's name is a swarm name");
    }
    if let Err(e) = swarm_ipc::domain::select(args.domain.as_deref()) {
        return swarm_entry::fail(ME, &e.to_string(), swarm_entry::USAGE);
    }
    if !args.listen.0.ip().is_loopback() && !args.allow_remote {
        return swarm_entry::fail(
            ME,
            &format!(
                "--listen {} is beyond this machine: every host that reaches it can pause and pace the swarm; add --allow-remote to mean it",
                args.listen
            ),
            swarm_entry::USAGE,
        );
    }
    swarm_ipc::start(ME);
    match live::serve(&args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // The player said why in its own line.
        Err(e)
            if e.downcast_ref::<replay::PlayerFailed>()
                .is_some_and(|p| p.0 == 2) =>
        {
            std::process::ExitCode::from(swarm_entry::USAGE)
        }
        Err(e) => swarm_entry::fail(ME, &format!("{e:#}"), swarm_entry::FAILURE),
    }
}
