//! The live server: attaches to a swarm as the monitor does (the same [`Source`], read-only but
//! for the viewer's controls), and serves what it reads over the Foxglove WebSocket protocol.
//!
//! It never makes the swarm wait. The swarm's samples overflow into the server's subscribers,
//! and a tick whose poses were overwritten is skipped. The server's own queue to each viewer
//! (the SDK's backlog) drops its oldest messages when the viewer stops reading. A frozen
//! viewer loses frames; the swarm loses no ticks.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use crossbeam::channel::{Receiver, Sender};
use foxglove::messages::{FrameTransforms, Log, PosesInFrame, SceneUpdate, log};
use foxglove::websocket::{
    AnyClient, Capability, GetParametersResponder, Parameter, ParameterHandler, ParameterValue,
    SetParametersResponder,
};
use foxglove::{Channel, Context, RawChannel, Schema, WebSocketServer};
use swarm_common::model::id::RobotId;
use swarm_common::model::state::Behaviour;
use swarm_ipc::node::StopFlag;
use swarm_monitor::app::{MAX_RATE, MIN_RATE, Request, WorldState};
use swarm_monitor::source::Source;

use crate::metrics::{self, Meter};
use crate::scene::{self, Robot, Style, Trails};
use crate::tracker::{Level, Tick, Tracker};
use crate::{ServeArgs, topics};

/// How often the swarm's samples are read. Each robot's queue at the server holds 4 poses, so
/// this catches every tick of a run paced up to 400 Hz (real time is 100); and a server that
/// woke more often took the agents' cores from them more often (a 16-robot swarm that ran
/// unpaced lost a quarter of its pace to a 2 ms poll).
const POLL: Duration = Duration::from_millis(10);
/// How often the status goes out when nothing changes.
const STATUS_EVERY: Duration = Duration::from_millis(500);
/// Above this many robots, metrics go out at the scene's rate, not every tick: a tick of
/// 4,096 robots is 8 million pairs for the closest one, on the cores the swarm runs on.
const METRICS_EVERY_TICK_UP_TO: usize = 256;
/// How much nicer than the swarm the server runs: on a machine the swarm keeps busy, the
/// scheduler gives the swarm the cores first.
const NICER: i32 = 10;

/// The server's channels.
pub struct Channels {
    /// `foxglove.SceneUpdate`.
    pub scene: Channel<SceneUpdate>,
    /// `foxglove.FrameTransforms`.
    pub tf: Channel<FrameTransforms>,
    /// `foxglove.PosesInFrame`.
    pub poses: Channel<PosesInFrame>,
    /// `foxglove.Log`.
    pub events: Channel<Log>,
    /// JSON metrics.
    pub metrics: Arc<RawChannel>,
    /// JSON status.
    pub status: Arc<RawChannel>,
}

impl Channels {
    /// Every channel, on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> anyhow::Result<Self> {
        let json = |topic: &str, schema: &serde_json::Value, name: &str| {
            ctx.channel_builder(topic)
                .message_encoding("json")
                .schema(Schema::new(
                    name,
                    "jsonschema",
                    schema.to_string().into_bytes(),
                ))
                .build_raw()
                .with_context(|| format!("cannot open channel {topic}"))
        };
        Ok(Self {
            scene: ctx.channel_builder(topics::SCENE).build(),
            tf: ctx.channel_builder(topics::TF).build(),
            poses: ctx.channel_builder(topics::POSES).build(),
            events: ctx.channel_builder(topics::EVENTS).build(),
            metrics: json(topics::METRICS, &metrics::schema(), "swarm.Metrics")?,
            status: json(topics::STATUS, &status_schema(), "swarm.Status")?,
        })
    }
}

/// The controls a viewer sets, as parameters.
pub mod params {
    /// Whether the run is paused (bool).
    pub const PAUSED: &str = "paused";
    /// The pace, ticks per second; 0 runs as fast as the robots go.
    pub const PACE_HZ: &str = "pace_hz";
    /// The robot whose `r_rep`/`r_att` circles are drawn (0: none).
    pub const SELECTED: &str = "selected_robot";
}

/// What the viewer sees of the controls, and the requests it made.
struct Controls {
    shown: Arc<Mutex<Vec<Parameter>>>,
    requests: Sender<Control>,
}

enum Control {
    Send(Request),
    Select(u32),
    /// A viewer connected.
    Viewer,
}

/// Tells the loop when a viewer connects (a replay starts playing then).
struct Arrivals(Sender<Control>);

impl foxglove::websocket::ServerListener for Arrivals {
    fn on_client_connect(&self) {
        let _ = self.0.try_send(Control::Viewer);
    }
}

/// A viewer's parameter, as a request: `Err` says why it is refused.
fn control_of(p: &Parameter) -> Result<Control, String> {
    let number = match &p.value {
        Some(ParameterValue::Float64(v)) => Some(*v),
        #[allow(clippy::cast_precision_loss)]
        Some(ParameterValue::Integer(v)) => Some(*v as f64),
        _ => None,
    };
    match (p.name.as_str(), &p.value, number) {
        (params::PAUSED, Some(ParameterValue::Bool(b)), _) => Ok(Control::Send(if *b {
            Request::Pause
        } else {
            Request::Resume
        })),
        (params::PACE_HZ, _, Some(r)) if r == 0.0 || (MIN_RATE..=MAX_RATE).contains(&r) => {
            Ok(Control::Send(Request::SetRate(r)))
        }
        (params::PACE_HZ, _, _) => Err(format!(
            "pace_hz must be 0 (as fast as possible) or from {MIN_RATE} to {MAX_RATE}"
        )),
        (params::SELECTED, _, Some(id)) if id >= 0.0 && id.fract() == 0.0 && id <= 1e6 =>
        {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            Ok(Control::Select(id as u32))
        }
        (name, _, _) => Err(format!("no parameter {name} of this type")),
    }
}

impl ParameterHandler for Controls {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let shown = self.shown.lock().map(|p| p.clone()).unwrap_or_default();
        responder.respond(
            shown
                .into_iter()
                .filter(|p| names.is_empty() || names.contains(&p.name))
                .collect(),
        );
    }

    fn set(
        &self,
        _client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        // The world's status says what took effect; the reply is what stands now.
        for p in &parameters {
            match control_of(p) {
                Ok(c) => {
                    let _ = self.requests.try_send(c);
                }
                Err(why) => eprintln!("swarm-foxglove: a viewer's {}: {why}", p.name),
            }
        }
        let shown = self.shown.lock().map(|p| p.clone()).unwrap_or_default();
        responder.respond(shown);
    }
}

/// The JSON schema of a status message.
fn status_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "swarm.Status",
        "type": "object",
        "properties": {
            "swarm": {"type": "string"},
            "state": {"type": "string"},
            "session": {"type": "string"},
            "tick": {"type": "integer"},
            "robots": {"type": "integer"},
            "alive": {"type": "integer"},
            "joined": {"type": "integer"},
            "pace_hz": {"type": "number", "description": "0: as fast as possible"},
            "ticks_per_s": {"type": "number"},
            "real_time_factor": {"type": "number"}
        }
    })
}

/// The robots of a whole tick, in id order.
fn robots_of(tick: &Tick) -> Vec<Robot> {
    tick.poses
        .iter()
        .filter_map(|p| {
            Some(Robot {
                id: RobotId::new(p.id)?,
                x: p.x,
                y: p.y,
                theta: p.theta,
                behaviour: Behaviour::from_index(p.behaviour).unwrap_or(Behaviour::Free),
            })
        })
        .collect()
}

/// The state of a served swarm between polls.
struct Served {
    tracker: Tracker,
    meter: Meter,
    trails: Trails,
    latest: Option<Tick>,
    drawn: Option<u64>,
    selected: Option<RobotId>,
    session: Option<u64>,
    last_scene: Option<Instant>,
    last_metrics: Option<Instant>,
    last_status: Option<(Instant, String)>,
    /// With `--replay`: where the playback is.
    replay: Option<Playback>,
}

/// A replay's playback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Playback {
    /// Paused until a viewer connects.
    Waiting,
    /// A viewer connected: play once the player is paused and attached.
    Asked,
    /// Playing (the viewer pauses and paces it from now on).
    Playing,
    /// The player finished.
    Ended,
}

/// Serves `args.swarm` until a stop signal.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let stop = StopFlag::on_signals()?;
    // Before any thread starts, so that the SDK's threads inherit it. A server that cannot be
    // nicer still serves.
    let _ = rustix::process::nice(NICER);
    let ctx = Context::new();
    let channels = Channels::new(&ctx)?;
    let (tx, rx) = crossbeam::channel::bounded(64);
    let shown = Arc::new(Mutex::new(Vec::new()));
    let mut source = Source::new(&args.swarm)?;
    let mut tracker = Tracker::new(&args.swarm);
    let mut player = match &args.replay {
        Some(record) => {
            let mut p = crate::replay::Player::start(
                record,
                &args.swarm,
                args.rate,
                args.domain.as_deref(),
            )?;
            // A record the player refuses is refused before anything is served.
            p.announced(&mut source, &mut tracker, &stop)?;
            Some(p)
        }
        None => None,
    };
    let (host, port) = args.listen.host_port();
    let server = WebSocketServer::new()
        .name("swarm-foxglove")
        .bind(host.clone(), port)
        .context(&ctx)
        .capabilities([Capability::Time])
        .listener(Arc::new(Arrivals(tx.clone())))
        .parameter_handler(Arc::new(Controls {
            shown: Arc::clone(&shown),
            requests: tx,
        }))
        .start_blocking()
        .with_context(|| format!("cannot serve on {}", args.listen))?;
    eprintln!(
        "swarm-foxglove: serving {} '{}' on ws://{host}:{} (Foxglove: Open connection)",
        if player.is_some() {
            "the replay"
        } else {
            "swarm"
        },
        args.swarm,
        server.port()
    );
    let mut served = Served {
        tracker,
        meter: Meter::default(),
        trails: Trails::new(args.trail_points as usize),
        latest: None,
        drawn: None,
        selected: args.selected.and_then(RobotId::new),
        session: None,
        last_scene: None,
        last_metrics: None,
        last_status: None,
        replay: player.as_ref().map(|_| Playback::Waiting),
    };
    let scene_every = Duration::from_secs_f64(1.0 / f64::from(args.scene_hz));
    let metrics_every = Duration::from_secs_f64(1.0 / f64::from(args.metrics_hz));
    while !stop.is_raised() {
        let started = Instant::now();
        if let Some(p) = player.as_mut()
            && p.poll()?
            && served.replay != Some(Playback::Ended)
        {
            served.replay = Some(Playback::Ended);
            eprintln!("swarm-foxglove: the replay ended; stop with Ctrl-C");
        }
        source.poll(&mut served.tracker);
        served.controls(&rx, &source);
        served.publish(&channels, scene_every, metrics_every);
        if let Some(params) = served.status(&channels) {
            if let Ok(mut s) = shown.lock() {
                s.clone_from(&params);
            }
            server.publish_parameter_values(params);
        }
        if let Some(t) = served.latest.as_ref() {
            let dt = served.tracker.app.status.map_or(0.01, |s| s.dt_s);
            server.broadcast_time(scene::nanos(t.step, dt));
        }
        if let Some(rest) = POLL.checked_sub(started.elapsed()) {
            std::thread::sleep(rest);
        }
    }
    drop(server.stop());
    Ok(())
}

impl Served {
    fn controls(&mut self, rx: &Receiver<Control>, source: &Source) {
        while let Ok(c) = rx.try_recv() {
            match c {
                Control::Send(r) => source.send(r),
                Control::Select(id) => {
                    self.selected = RobotId::new(id);
                    self.drawn = None;
                }
                Control::Viewer if self.replay == Some(Playback::Waiting) => {
                    self.replay = Some(Playback::Asked);
                }
                Control::Viewer => {}
            }
        }
        if self.replay == Some(Playback::Asked) && self.tracker.app.state == WorldState::Paused {
            source.send(Request::Resume);
            self.replay = Some(Playback::Playing);
        }
    }

    fn publish(&mut self, ch: &Channels, scene_every: Duration, metrics_every: Duration) {
        let t = &mut self.tracker;
        let session = t.app.announcement.as_ref().map(|a| a.session);
        if session != self.session {
            self.session = session;
            self.trails.clear();
            self.meter.clear();
            self.latest = None;
            self.drawn = None;
        }
        for e in t.take_events() {
            ch.events.log(&Log {
                timestamp: Some(scene::timestamp(
                    e.tick,
                    t.app.status.map_or(0.01, |s| s.dt_s),
                )),
                level: match e.level {
                    Level::Info => log::Level::Info,
                    Level::Warning => log::Level::Warning,
                } as i32,
                message: e.message,
                name: e.kind.to_owned(),
                ..Log::default()
            });
        }
        let ticks = t.take_ticks();
        let Some(cfg) = self.tracker.app.announcement.as_ref().map(|a| &a.config) else {
            return;
        };
        let every = if cfg.robots.len() <= METRICS_EVERY_TICK_UP_TO {
            metrics_every
        } else {
            scene_every.max(metrics_every)
        };
        for tick in ticks {
            // At most one a period: the first whole tick after it.
            let due = self.last_metrics.is_none_or(|l| l.elapsed() >= every);
            if ch.metrics.has_sinks() && due {
                self.last_metrics = Some(Instant::now());
                let m = self.meter.measure(tick.step, cfg, &tick.poses);
                if let Ok(bytes) = serde_json::to_vec(&m) {
                    ch.metrics.log(&bytes);
                }
            }
            self.latest = Some(tick);
        }
        let Some(latest) = &self.latest else { return };
        if self.drawn == Some(latest.step)
            || self.last_scene.is_some_and(|l| l.elapsed() < scene_every)
        {
            return;
        }
        self.drawn = Some(latest.step);
        self.last_scene = Some(Instant::now());
        let stamp = scene::timestamp(latest.step, cfg.dt_s);
        let robots = robots_of(latest);
        // A trail point per scene, as the monitor keeps one per frame: a trail spans the same
        // wall time however fast the swarm runs.
        self.trails.push(&robots);
        let style = Style::new(self.tracker.app.bands(), self.selected);
        ch.scene
            .log(&scene::scene(stamp, &robots, &self.trails, &style));
        ch.tf.log(&scene::transforms(stamp, &robots));
        ch.poses.log(&scene::poses(stamp, &robots));
    }

    /// Publishes the status when it changed or is due; returns the controls' values when they
    /// changed.
    fn status(&mut self, ch: &Channels) -> Option<Vec<Parameter>> {
        let app = &self.tracker.app;
        let s = app.status;
        let body = serde_json::json!({
            "swarm": app.swarm,
            "state": app.state.label(),
            "session": app.announcement.as_ref().map(|a| format!("{:016x}", a.session)),
            "tick": s.map(|s| s.tick),
            "robots": app.robots.len(),
            "alive": s.map(|s| s.alive),
            "joined": s.map(|s| s.joined),
            "pace_hz": s.map(|s| s.rate_hz),
            "ticks_per_s": s.map(|s| s.ticks_per_s),
            "real_time_factor": s.map(|s| s.ticks_per_s * s.dt_s),
        });
        // The controls change with the state and the pace, not with the tick.
        let key = format!(
            "{}|{:?}|{:?}",
            app.state.label(),
            s.map(|s| s.rate_hz.to_bits()),
            self.selected
        );
        let changed = self.last_status.as_ref().is_none_or(|(_, k)| *k != key);
        if changed
            || self
                .last_status
                .as_ref()
                .is_some_and(|(at, _)| at.elapsed() >= STATUS_EVERY)
        {
            ch.status.log(body.to_string().as_bytes());
            self.last_status = Some((Instant::now(), key));
        }
        changed.then(|| {
            vec![
                Parameter::bool(params::PAUSED, app.state == WorldState::Paused),
                Parameter::float64(params::PACE_HZ, app.rate()),
                Parameter::integer(
                    params::SELECTED,
                    self.selected.map_or(0, |id| i64::from(id.get())),
                ),
            ]
        })
    }
}
