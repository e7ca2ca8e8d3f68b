//! An intruder for the trust tests, in two parts.
//!
//! `intruder steal PATH`: what a process of another user tries (the test runs it under
//! `setpriv --reuid`): connects to a swarm's name claim at PATH and asks for what the holder
//! hands out. Prints what happened in one line and exits 0 if it was handed a descriptor, 3 if
//! it could not connect, 4 if it connected and got nothing.
//!
//! `intruder tamper SWARM SECONDS`: what a process of the swarm's own user can do to the
//! world's doorbell: it is handed the page like any agent and overwrites its words (the
//! expected answers, the spin hint) with junk as fast as it can for SECONDS, through the file,
//! as another program would, or until the world is gone. Prints how many writes it made.

use std::io::IoSliceMut;
use std::mem::MaybeUninit;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use rustix::net::{RecvAncillaryBuffer, RecvAncillaryMessage, RecvFlags, SocketAddrUnix};

fn steal(path: &str) -> ExitCode {
    let socket = rustix::net::socket(
        rustix::net::AddressFamily::UNIX,
        rustix::net::SocketType::STREAM,
        None,
    )
    .expect("a socket");
    let Ok(addr) = SocketAddrUnix::new(path) else {
        println!("refused: no such address");
        return ExitCode::from(3);
    };
    if let Err(e) = rustix::net::connect(&socket, &addr) {
        println!("refused: {e}");
        return ExitCode::from(3);
    }
    let _ = rustix::net::sockopt::set_socket_timeout(
        &socket,
        rustix::net::sockopt::Timeout::Recv,
        Some(Duration::from_secs(2)),
    );
    let mut byte = [0u8; 1];
    let mut space = [MaybeUninit::uninit(); rustix::cmsg_space!(ScmRights(1))];
    let mut control = RecvAncillaryBuffer::new(&mut space);
    let got = rustix::net::recvmsg(
        &socket,
        &mut [IoSliceMut::new(&mut byte)],
        &mut control,
        RecvFlags::CMSG_CLOEXEC,
    );
    let handed = got.is_ok()
        && control.drain().any(|m| match m {
            RecvAncillaryMessage::ScmRights(mut fds) => fds.next().is_some(),
            _ => false,
        });
    if handed {
        println!("handed a descriptor");
        ExitCode::SUCCESS
    } else {
        println!("connected, handed nothing");
        ExitCode::from(4)
    }
}

/// The words overwritten: everything between the ring count and the robots' signal counts
/// (the spin hint, the expected answers, the world's wake word; see `swarm_ipc::doorbell`).
/// Junk in the ring count or a signal is a forged ring or `done`, which the forger covers.
const WORDS_AT: u64 = 12;
const WORDS: usize = 3;
fn tamper(swarm: &str, secs: f64) -> ExitCode {
    let Ok(swarm) = swarm.parse::<swarm_ipc::wire::service_names::SwarmName>() else {
        eprintln!("intruder: {swarm} is not a swarm name");
        return ExitCode::from(2);
    };
    let swarm = &swarm;
    let deadline = Instant::now() + Duration::from_secs_f64(secs);
    let bell = loop {
        match swarm_ipc::doorbell::Doorbell::of_world(swarm) {
            Ok((_, bell)) => break bell,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => {
                eprintln!("intruder: {e}");
                return ExitCode::from(1);
            }
        }
    };
    let Ok(world) = swarm_ipc::claim::ClaimName::world(swarm) else {
        return ExitCode::from(2);
    };
    let mut writes = 0u64;
    let mut junk = 0u32;
    while Instant::now() < deadline {
        if writes.is_multiple_of(4096) && swarm_ipc::claim::holder(&world).is_none() {
            break;
        }
        junk = junk.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let word = [0, u32::MAX, junk][(writes % 3) as usize].to_le_bytes();
        let block: Vec<u8> = std::iter::repeat_n(word, WORDS).flatten().collect();
        if rustix::io::pwrite(bell.fd(), &block, WORDS_AT).is_err() {
            break;
        }
        writes += 1;
        if writes.is_multiple_of(64) {
            std::thread::yield_now();
        }
    }
    println!("{writes}");
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    match (args.get(1).map(String::as_str), args.get(2), args.get(3)) {
        (Some("steal"), Some(path), None) => steal(path),
        (Some("tamper"), Some(swarm), Some(secs)) => match secs.parse::<f64>() {
            Ok(s) if s.is_finite() && s >= 0.0 => tamper(swarm, s),
            _ => ExitCode::from(2),
        },
        _ => {
            eprintln!("usage: intruder steal PATH | intruder tamper SWARM SECONDS");
            ExitCode::from(2)
        }
    }
}
