//! A monitor state filled with a synthetic swarm, for tests and the frame benchmark.

use swarm_common::run::preset;
use swarm_ipc::wire::{Announcement, PoseMsg, RunState, StatusMsg, Topology};

use crate::app::{App, TRAIL_FRAMES};

/// An attached, running monitor of `robots` robots on the ring layout, with full trails.
pub fn synthetic(robots: usize) -> App {
    let mut cfg = preset::by_name("flock-2d").expect("preset exists");
    cfg.set_robot_count(robots).expect("valid count");
    let mut app = App::new(&"synthetic".parse().expect("a swarm name"));
    app.attach(Announcement {
        session: 7,
        replay: false,
        world_pid: 1,
        topology: Topology::Relay,
        bounded: false,
        config: cfg.clone(),
        resume: None,
        checkpoint_every: 0,
    });
    for frame in 0..TRAIL_FRAMES {
        for (i, p) in cfg.robots.iter().enumerate() {
            let t = frame as f64 * 0.05 + i as f64;
            let behaviour = u8::try_from(i % 3).expect("< 3");
            let mut bsrt = [0u64; 4];
            bsrt[usize::from(behaviour)] = 10 + frame as u64;
            app.ingest_pose(&PoseMsg {
                session: 7,
                step: frame as u64 + 1,
                id: swarm_common::model::id::RobotId::from_index(i).get(),
                pid: 1000 + u32::try_from(i).expect("fits"),
                behaviour,
                flags: 2,
                x: p.x + t.cos(),
                y: p.y + t.sin(),
                theta: t,
                v: 1.0,
                omega: 0.5,
                nearest: 14.0,
                farthest: 30.0,
                bsrt,
                switches: i as u64,
                ..PoseMsg::default()
            });
        }
        app.push_frame();
    }
    app.ingest_status(&StatusMsg {
        session: 7,
        tick: TRAIL_FRAMES as u64 + 1,
        state: RunState::Running.code(),
        robots: u32::try_from(robots).expect("fits"),
        alive: u32::try_from(robots).expect("fits"),
        joined: u32::try_from(robots).expect("fits"),
        rate_hz: 100.0,
        ticks_per_s: 100.0,
        dt_s: 0.01,
    });
    app
}
