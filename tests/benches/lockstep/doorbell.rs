//! The true floor of the relay: the project's own doorbell and its own services, with nothing
//! else. The world publishes the positions of every robot and rings; each of N processes reads
//! the N positions in place, publishes one pose on its shard and signals; the world waits for
//! the last signal and reads the poses. No model, no roster, no checks, no records: what is left
//! of a tick when the swarm's work is taken out.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use swarm_common::model::id::RobotId;
use swarm_ipc::claim::{self, Claim};
use swarm_ipc::doorbell::{Doorbell, MAX_SPIN};
use swarm_ipc::wire::{PeerPos, PoseMsg};

/// Robots per pose service, as the project shards them.
const SHARD: usize = 64;

/// Positions with this step tell the agents to stop.
const STOP_STEP: u64 = u64::MAX;

fn name(s: &str) -> ServiceName {
    ServiceName::new(s).expect("valid name")
}

fn claim_name(swarm: &str) -> claim::ClaimName {
    claim::ClaimName::other(&format!("bench-{swarm}"), "bell").expect("the user's directory")
}

/// One agent of the floor: wait for the ring, read the positions in place, publish, signal.
pub fn agent(swarm: &str, id: usize) {
    let node = super::node();
    let (_, fd) = claim::fetch(&claim_name(swarm), Duration::from_secs(30)).expect("a doorbell");
    let bell = Doorbell::open(fd).expect("the doorbell");
    let robot = RobotId::new(u32::try_from(id).expect("id")).expect("an id from 1");
    let publisher = node
        .service_builder(&name(&format!(
            "bench/{swarm}/pose/{}",
            robot.index() / SHARD
        )))
        .publish_subscribe::<PoseMsg>()
        .open()
        .expect("pose")
        .publisher_builder()
        .create()
        .expect("publisher");
    let positions = node
        .service_builder(&name(&format!("bench/{swarm}/positions")))
        .publish_subscribe::<[PeerPos]>()
        .open()
        .expect("positions")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    // The count before the join's signal: the first tick may ring the moment the world has it.
    let mut rung = bell.seen();
    bell.signal(robot, false);
    loop {
        bell.wait(rung, Duration::from_secs(5));
        rung = bell.seen();
        let mut latest = None;
        while let Some(s) = positions.receive().expect("receive") {
            latest = Some(s);
        }
        let Some(sample) = latest else { continue };
        let all = sample.payload();
        if all.first().is_none_or(|p| p.step == STOP_STEP) {
            return;
        }
        let seen: f64 = all.iter().map(|p| p.x + p.y).sum();
        std::hint::black_box(seen);
        let msg = PoseMsg {
            step: all[0].step + 1,
            id: robot.get(),
            x: f64::from(robot.get()),
            ..PoseMsg::default()
        };
        drop(sample);
        publisher
            .loan_uninit()
            .expect("loan")
            .write_payload(msg)
            .send()
            .expect("send");
        bell.signal(robot, true);
    }
}

/// The world's ports of the floor: a subscriber on every pose shard, the positions publisher.
struct WorldSide {
    shards: Vec<iceoryx2::port::subscriber::Subscriber<ipc::Service, PoseMsg, ()>>,
    positions: iceoryx2::port::publisher::Publisher<ipc::Service, [PeerPos], ()>,
}

impl WorldSide {
    fn create(node: &Node<ipc::Service>, swarm: &str, n: usize) -> Self {
        let shards = (0..n.div_ceil(SHARD))
            .map(|s| {
                node.service_builder(&name(&format!("bench/{swarm}/pose/{s}")))
                    .publish_subscribe::<PoseMsg>()
                    .max_publishers(SHARD + 2)
                    .max_subscribers(2)
                    .max_nodes(n + 4)
                    .subscriber_max_buffer_size(4)
                    .create()
                    .expect("pose")
                    .subscriber_builder()
                    .create()
                    .expect("subscriber")
            })
            .collect();
        let positions = node
            .service_builder(&name(&format!("bench/{swarm}/positions")))
            .publish_subscribe::<[PeerPos]>()
            .max_subscribers(n + 4)
            .max_nodes(n + 4)
            .subscriber_max_buffer_size(2)
            .create()
            .expect("positions")
            .publisher_builder()
            .initial_max_slice_len(n)
            .create()
            .expect("positions publisher");
        Self { shards, positions }
    }

    fn publish(&self, all: &[PeerPos]) {
        self.positions
            .loan_slice_uninit(all.len())
            .expect("loan")
            .write_from_fn(|i| all[i])
            .send()
            .expect("send");
    }

    /// Takes every pose in: the positions of the next tick.
    fn drain(&self, all: &mut [PeerPos]) {
        for sub in &self.shards {
            while let Some(s) = sub.receive().expect("receive") {
                if let Some(p) = all.get_mut(s.id as usize - 1) {
                    p.x = s.x;
                }
            }
        }
    }
}

/// Waits until each of the first `counts.len()` robots has signalled once more.
fn wait_all(bell: &Doorbell, counts: &mut [u32], signalled: &mut [bool]) {
    signalled.fill(false);
    let mut left = signalled.len();
    let deadline = Instant::now() + Duration::from_secs(120);
    while left > 0 {
        assert!(Instant::now() < deadline, "floor agents stopped answering");
        let up = bell.up();
        bell.take_signals(counts, |id| {
            if !std::mem::replace(&mut signalled[id.index()], true) {
                left -= 1;
            }
        });
        if left > 0 {
            bell.wait_up(up, Duration::from_millis(100));
        }
    }
}

/// Ticks per second of the floor with `n` agents over `ticks` ticks.
pub fn star(n: usize, ticks: u64) -> f64 {
    let swarm = format!("bell{}-{n}", std::process::id());
    let node = super::node();
    let world = WorldSide::create(&node, &swarm, n);
    let bell = Doorbell::create().expect("a doorbell");
    let _claim = Claim::take_serving(
        &claim_name(&swarm),
        Some(bell.fd().try_clone_to_owned().expect("a descriptor")),
    )
    .expect("the bench's name");
    let exe = std::env::current_exe().expect("bench exe");
    let mut children: Vec<Child> = (1..=n)
        .map(|id| {
            Command::new(&exe)
                .args(["--doorbell-agent", &swarm, &id.to_string()])
                .stdin(Stdio::null())
                .spawn()
                .expect("spawn a floor agent")
        })
        .collect();
    let (mut counts, mut signalled) = (vec![0u32; n], vec![false; n]);
    wait_all(&bell, &mut counts, &mut signalled);
    let mut all: Vec<PeerPos> = (1..=n)
        .map(|id| PeerPos {
            id: u32::try_from(id).expect("id"),
            usable: 1,
            ..PeerPos::default()
        })
        .collect();
    let mut last = Duration::ZERO;
    let start = Instant::now();
    for step in 0..ticks {
        let tick = Instant::now();
        // The project's own policy: agents spin for a short tick, sleep for a long one.
        bell.set_spin(if last <= MAX_SPIN {
            last
        } else {
            Duration::ZERO
        });
        bell.expect(u32::try_from(n).expect("n"));
        for p in &mut all {
            p.step = step;
        }
        world.publish(&all);
        bell.ring();
        wait_all(&bell, &mut counts, &mut signalled);
        world.drain(&mut all);
        last = tick.elapsed();
    }
    let rate = ticks as f64 / start.elapsed().as_secs_f64();
    for p in &mut all {
        p.step = STOP_STEP;
    }
    world.publish(&all);
    bell.ring();
    for c in &mut children {
        let _ = c.wait();
    }
    rate
}
