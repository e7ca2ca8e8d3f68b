//! `swarm-bridge`: carries one swarm's lockstep between hosts over zenoh. One runs on the
//! world's host (`--listen`) and one on every other host (`--connect`, with the robots whose
//! agents run there). Agents and the world keep talking only to their local shared-memory services;
//! the bridges are the only processes that know there is a network.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use swarm_bridge::{BridgeError, FarArgs, HomeArgs, far, home, link};
use swarm_ipc::wire::service_names::SwarmName;

/// Where `--listen` alone listens: this machine only.
const LOOPBACK: &str = "tcp/127.0.0.1:7447";

/// The longest a bridge waits for its world.
const MAX_WAIT_S: f64 = 86_400.0;

#[derive(Debug, Parser)]
#[command(
    name = "swarm-bridge",
    version,
    about = "Carries a swarm's lockstep between hosts (shared-memory domains) over zenoh",
    after_help = "On the world's host:  swarm-bridge --swarm demo --listen tcp/0.0.0.0:7447 --allow-remote\n\
On every other host:  swarm-bridge --swarm demo --connect tcp/WORLD-HOST:7447 --robots 3-4\n\
Without --key-file the link is not authenticated: whoever reaches the endpoint can join as a far \
host. --listen alone listens on this machine's loopback (tcp/127.0.0.1:7447); reach it from \
other hosts through a tunnel (ssh -L, WireGuard), or listen beyond it with --allow-remote and a \
--key-file that every bridge of the swarm shares.\n\
A far bridge whose link goes down keeps its agents and reconnects for --heal-s; its robots rejoin \
when the link is back. Only the relay topology crosses hosts. Exit codes: 0 the run ended or the bridge was stopped, \
1 runtime failure (unreachable, refused, the other side gone), 2 bad usage."
)]
struct Args {
    /// Name of the swarm.
    #[arg(long, value_name = "NAME")]
    swarm: SwarmName,
    /// On the world's host: where far hosts connect (tcp/ADDR:PORT; alone, this machine's
    /// loopback).
    #[arg(
        long,
        value_name = "ENDPOINT",
        conflicts_with = "connect",
        num_args = 0..=1,
        default_missing_value = LOOPBACK
    )]
    listen: Option<String>,
    /// On the world's host: listen on an address other machines can reach. The link carries no
    /// authentication, so anyone who reaches it can join as a far host.
    #[arg(long, requires = "listen")]
    allow_remote: bool,
    /// A key every bridge of the swarm shares (a file only its owner may read, 16 bytes or
    /// more): each batch is signed with it, and one whose signature fails is dropped.
    #[arg(long, value_name = "PATH")]
    key_file: Option<std::path::PathBuf>,
    /// On a far host: the world's host's bridge (tcp/ADDR:PORT).
    #[arg(long, value_name = "ENDPOINT", requires = "robots")]
    connect: Option<String>,
    /// On a far host: the robots whose agents run here, FIRST-LAST.
    #[arg(long, value_name = "FIRST-LAST")]
    robots: Option<String>,
    /// This host's name on the swarm (default: its domain, else the machine's host name).
    #[arg(long, value_name = "NAME")]
    host: Option<String>,
    /// The shared-memory domain of this host's processes (default: the host's single domain).
    #[arg(long, value_name = "NAME", env = "SWARM_DOMAIN")]
    domain: Option<String>,
    /// How long to wait for the other side: on the world's host for the world to announce its
    /// run, on a far host for the world's host to answer.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    wait_s: f64,
    /// On a far host: how long to keep this host's agents and reconnect while the link to the
    /// world's host is down (0: leave at once, as when the world is gone) [default: 60].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    heal_s: Option<f64>,
}

/// How long a far host waits for its link to come back, unless `--heal-s` says otherwise.
const DEFAULT_HEAL_S: f64 = 60.0;

fn parse_range(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--robots '{s}': expected FIRST-LAST, robot ids from 1 (e.g. 3-4)");
    let (a, b) = s.split_once('-').unwrap_or((s, s));
    let (first, last) = (
        a.trim().parse::<u32>().map_err(|_| bad())?,
        b.trim().parse::<u32>().map_err(|_| bad())?,
    );
    if first == 0 || first > last {
        return Err(bad());
    }
    Ok((first, last))
}

fn machine_host_name() -> String {
    let n = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let clean: String = n
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        .take(32)
        .collect();
    if clean.is_empty() {
        "host".into()
    } else {
        clean
    }
}

fn run(args: &Args) -> Result<(), BridgeError> {
    swarm_ipc::domain::select(args.domain.as_deref())?;
    swarm_ipc::start("swarm-bridge");
    if !(0.0..=MAX_WAIT_S).contains(&args.wait_s) {
        return Err(BridgeError::Usage(format!(
            "--wait-s {}: expected 0 to {MAX_WAIT_S} s",
            args.wait_s
        )));
    }
    let wait = Duration::from_secs_f64(args.wait_s);
    let heal_s = args.heal_s.unwrap_or(DEFAULT_HEAL_S);
    if !(0.0..=MAX_WAIT_S).contains(&heal_s) {
        return Err(BridgeError::Usage(format!(
            "--heal-s {heal_s}: expected 0 to {MAX_WAIT_S} s"
        )));
    }
    let key = args
        .key_file
        .as_deref()
        .map(swarm_bridge::key::SharedKey::read)
        .transpose()
        .map_err(BridgeError::Usage)?;
    match (&args.listen, &args.connect) {
        (Some(listen), None) => {
            link::check_endpoint(listen).map_err(BridgeError::Usage)?;
            if !args.allow_remote && !link::is_loopback(listen) {
                return Err(BridgeError::Usage(format!(
                    "--listen {listen} can be reached from other machines, and whoever reaches it can join the swarm: add --allow-remote to mean it (with --key-file, so that only the swarm's bridges are heard), or listen on loopback and tunnel"
                )));
            }
            if args.robots.is_some() {
                return Err(BridgeError::Usage(
                    "--robots names a far host's robots; the world's host bridges every robot it is asked for".into(),
                ));
            }
            if args.heal_s.is_some() {
                return Err(BridgeError::Usage(
                    "--heal-s is how long a far host (--connect) waits for its link; the world's host keeps listening as long as its world runs".into(),
                ));
            }
            home::run(&HomeArgs {
                swarm: args.swarm.clone(),
                listen: listen.clone(),
                wait,
                key,
            })
        }
        (None, Some(connect)) => {
            link::check_endpoint(connect).map_err(BridgeError::Usage)?;
            let robots = parse_range(args.robots.as_deref().unwrap_or_default())
                .map_err(BridgeError::Usage)?;
            let host = args.host.clone().unwrap_or_else(|| {
                args.domain.clone().unwrap_or_else(machine_host_name)
            });
            link::check_host(&host).map_err(BridgeError::Usage)?;
            far::run(&FarArgs {
                swarm: args.swarm.clone(),
                wait,
                connect: connect.clone(),
                robots,
                host,
                key,
                heal: Duration::from_secs_f64(heal_s),
            })
        }
        _ => Err(BridgeError::Usage(
            "give --listen ENDPOINT (on the world's host) or --connect ENDPOINT --robots FIRST-LAST (on another host)".into(),
        )),
    }
}

fn main() -> ExitCode {
    let args: Args = match swarm_entry::parse("swarm-bridge") {
        Ok(a) => a,
        Err(code) => return code,
    };
    swarm_entry::finish(
        "swarm-bridge",
        run(&args).map_err(|e| {
            let code = e.exit_code();
            (e, code)
        }),
    )
}
