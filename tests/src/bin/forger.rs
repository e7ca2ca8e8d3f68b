//! A hostile neighbour for the trust tests: a process of the same user that knows a swarm's name
//! and publishes poses in another robot's name on the swarm's pose service, a non-finite one for
//! every tick it sees, plus a join in that robot's name. It holds no claim on the robot's name,
//! so the world must ignore all of it.
//!
//! `forger SWARM ID SECONDS`

use std::process::ExitCode;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::{Announcement, PoseMsg, TickMsg, service_names};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (Some(swarm), Some(id), Some(secs)) = (
        args.get(1),
        args.get(2).and_then(|a| a.parse::<u32>().ok()),
        args.get(3).and_then(|a| a.parse::<f64>().ok()),
    ) else {
        eprintln!("usage: forger SWARM ID SECONDS");
        return ExitCode::from(2);
    };
    set_log_level(LogLevel::Fatal);
    let deadline = Instant::now() + Duration::from_secs_f64(secs);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .expect("a node");
    let name = |s: String| ServiceName::new(&s).expect("a service name");
    // Wait for the world's announcement: it names the session to forge.
    let (config, ticks, poses) = loop {
        let open = || -> Option<_> {
            let config = node
                .service_builder(&name(service_names::config(swarm)))
                .publish_subscribe::<[u8]>()
                .open()
                .ok()?
                .subscriber_builder()
                .create()
                .ok()?;
            let ticks = node
                .service_builder(&name(service_names::tick(swarm)))
                .publish_subscribe::<TickMsg>()
                .open()
                .ok()?
                .subscriber_builder()
                .create()
                .ok()?;
            let poses = node
                .service_builder(&name(service_names::pose(swarm)))
                .publish_subscribe::<PoseMsg>()
                .open()
                .ok()?
                .publisher_builder()
                .create()
                .ok()?;
            Some((config, ticks, poses))
        };
        if let Some(p) = open() {
            break p;
        }
        if Instant::now() > deadline {
            return ExitCode::from(1);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let session = loop {
        if let Ok(Some(s)) = config.receive()
            && let Ok(a) = Announcement::from_bytes(s.payload())
        {
            break a.session;
        }
        if Instant::now() > deadline {
            return ExitCode::from(1);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let forged = |step: u64, flags: u8| PoseMsg {
        session,
        step,
        id,
        pid: std::process::id(),
        flags,
        x: f64::NAN,
        ..PoseMsg::default()
    };
    let _ = poses.send_copy(forged(0, flags::JOIN));
    let mut sent = 0u64;
    while Instant::now() < deadline {
        while let Ok(Some(t)) = ticks.receive() {
            if t.session == session {
                let _ = poses.send_copy(forged(t.tick + 1, 0));
                let _ = poses.send_copy(forged(t.tick + 1, flags::PEER_FAULT));
                sent += 2;
            }
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    println!("{sent}");
    ExitCode::SUCCESS
}
