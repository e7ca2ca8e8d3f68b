//! Claims on names that only one live process may hold at a time: the world of a swarm, the
//! agent of one robot id. A claim is a listening Unix socket in Linux's abstract namespace:
//! binding it is one system call whatever the size of the swarm (listing iceoryx2's nodes to
//! find a namesake costs O(N) file reads per process, O(N²) for a swarm that starts at once),
//! the kernel releases it the moment its process dies, and it leaves no file behind. Whoever
//! connects to it learns the holder's pid from the kernel (`SO_PEERCRED`), so the pid cannot be
//! forged by the holder.

use std::io::{IoSlice, IoSliceMut};
use std::mem::MaybeUninit;
use std::os::fd::{AsFd as _, BorrowedFd, OwnedFd};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use rustix::net::sockopt::Timeout;
use rustix::net::{
    AddressFamily, RecvAncillaryBuffer, RecvAncillaryMessage, RecvFlags, SendAncillaryBuffer,
    SendAncillaryMessage, SendFlags, Shutdown, SocketAddrUnix, SocketFlags, SocketType, accept,
    bind, connect, listen, recvmsg, sendmsg, shutdown, socket_with, sockopt,
};

/// A name this process holds until it drops the claim or exits. A thread accepts and closes
/// every connection at once (that is how others ask whose the name is), so the listen queue
/// never fills and nobody who asks is kept waiting.
#[derive(Debug)]
pub struct Claim {
    socket: Arc<OwnedFd>,
    acceptor: Option<JoinHandle<()>>,
}

/// Abstract names are at most 107 bytes; a longer name is hashed into the tail, which keeps
/// it unique in practice and fixed in length.
fn address(name: &str) -> std::io::Result<SocketAddrUnix> {
    let full = format!("swarm-claim/{name}");
    let bytes = if full.len() <= 100 {
        full.into_bytes()
    } else {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in full.bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{}#{h:016x}", &full[..80]).into_bytes()
    };
    Ok(SocketAddrUnix::new_abstract_name(&bytes)?)
}

fn unix_socket() -> std::io::Result<OwnedFd> {
    Ok(socket_with(
        AddressFamily::UNIX,
        SocketType::STREAM,
        SocketFlags::CLOEXEC,
        None,
    )?)
}

impl Claim {
    /// Takes `name`; `Err(pid)` if a live process holds it (`pid` 0 if the kernel would not
    /// say whose it is).
    pub fn take(name: &str) -> Result<Self, u32> {
        Self::take_serving(name, None)
    }

    /// Takes `name` and hands `serve` (a duplicate of it, by `SCM_RIGHTS`) to every process
    /// that connects: the world hands out its doorbell so, and only the process that holds the
    /// name can.
    pub fn take_serving(name: &str, serve: Option<OwnedFd>) -> Result<Self, u32> {
        let taken = || holder(name).unwrap_or(0);
        let addr = address(name).map_err(|_| taken())?;
        let socket = unix_socket().map_err(|_| taken())?;
        match bind(&socket, &addr) {
            Ok(()) => {
                listen(&socket, 64).map_err(|_| taken())?;
                let socket = Arc::new(socket);
                let listener = Arc::clone(&socket);
                let acceptor = std::thread::Builder::new()
                    .name("swarm-claim".into())
                    .spawn(move || {
                        while let Ok(peer) = accept(&*listener) {
                            if let Some(fd) = &serve {
                                hand_over(&peer, fd.as_fd());
                            }
                        }
                    })
                    .map_err(|_| taken())?;
                Ok(Self {
                    socket,
                    acceptor: Some(acceptor),
                })
            }
            Err(_) => Err(taken()),
        }
    }
}

impl Drop for Claim {
    /// Wakes the acceptor (a shut-down listener fails its `accept`) and waits for it, so the
    /// name is free when the claim is gone.
    fn drop(&mut self) {
        let _ = shutdown(&*self.socket, Shutdown::Both);
        if let Some(a) = self.acceptor.take() {
            let _ = a.join();
        }
    }
}

/// Sends `fd` to `peer` without waiting: a peer that only asked whose the name is has hung up
/// already, and must not cost the holder a `SIGPIPE` or a blocked acceptor.
fn hand_over(peer: &OwnedFd, fd: BorrowedFd<'_>) {
    let fds = [fd];
    let mut space = [MaybeUninit::uninit(); rustix::cmsg_space!(ScmRights(1))];
    let mut control = SendAncillaryBuffer::new(&mut space);
    if control.push(SendAncillaryMessage::ScmRights(&fds)) {
        let _ = sendmsg(
            peer,
            &[IoSlice::new(b"d")],
            &mut control,
            SendFlags::NOSIGNAL | SendFlags::DONTWAIT,
        );
    }
}

/// The pid of the live process that holds `name` and what it hands out (see
/// [`Claim::take_serving`]), if a live process holds it and hands something out.
pub fn fetch(name: &str, wait: Duration) -> Option<(u32, OwnedFd)> {
    let addr = address(name).ok()?;
    let socket = unix_socket().ok()?;
    connect(&socket, &addr).ok()?;
    let cred = sockopt::socket_peercred(&socket).ok()?;
    let pid = u32::try_from(cred.pid.as_raw_nonzero().get()).ok()?;
    sockopt::set_socket_timeout(&socket, Timeout::Recv, Some(wait)).ok()?;
    let mut byte = [0u8; 1];
    let mut space = [MaybeUninit::uninit(); rustix::cmsg_space!(ScmRights(1))];
    let mut control = RecvAncillaryBuffer::new(&mut space);
    recvmsg(
        &socket,
        &mut [IoSliceMut::new(&mut byte)],
        &mut control,
        RecvFlags::CMSG_CLOEXEC,
    )
    .ok()?;
    control.drain().find_map(|m| match m {
        RecvAncillaryMessage::ScmRights(mut fds) => fds.next().map(|fd| (pid, fd)),
        _ => None,
    })
}

/// The pid of the live process that holds `name`, if one does.
pub fn holder(name: &str) -> Option<u32> {
    let addr = address(name).ok()?;
    let socket = unix_socket().ok()?;
    connect(&socket, &addr).ok()?;
    let cred = sockopt::socket_peercred(&socket).ok()?;
    u32::try_from(cred.pid.as_raw_nonzero().get()).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_is_held_once_and_freed_with_its_claim() {
        let name = format!("test/{}/claim", std::process::id());
        assert_eq!(holder(&name), None);
        let claim = Claim::take(&name).unwrap();
        assert_eq!(holder(&name), Some(std::process::id()));
        assert_eq!(Claim::take(&name).unwrap_err(), std::process::id());
        drop(claim);
        assert_eq!(holder(&name), None);
        assert!(Claim::take(&name).is_ok());
    }

    #[test]
    fn the_holder_hands_out_what_it_serves() {
        let name = format!("test/{}/serve", std::process::id());
        let served = rustix::fs::memfd_create("served", rustix::fs::MemfdFlags::CLOEXEC).unwrap();
        rustix::fs::ftruncate(&served, 123).unwrap();
        let _claim = Claim::take_serving(&name, Some(served)).unwrap();
        // Asking whose the name is, and leaving, does not disturb the holder.
        assert_eq!(holder(&name), Some(std::process::id()));
        let (pid, fd) = fetch(&name, Duration::from_secs(10)).unwrap();
        assert_eq!(pid, std::process::id());
        assert_eq!(rustix::fs::fstat(&fd).unwrap().st_size, 123);
        let plain = format!("test/{}/plain", std::process::id());
        let _other = Claim::take(&plain).unwrap();
        assert!(fetch(&plain, Duration::from_millis(200)).is_none());
    }

    #[test]
    fn many_askers_never_fill_the_queue() {
        let name = format!("test/{}/askers", std::process::id());
        let _claim = Claim::take(&name).unwrap();
        for _ in 0..500 {
            assert_eq!(holder(&name), Some(std::process::id()));
        }
    }

    #[test]
    fn long_names_still_claim_distinct_addresses() {
        let a = format!("{}/a", "x".repeat(120));
        let b = format!("{}/b", "x".repeat(120));
        let _ca = Claim::take(&a).unwrap();
        assert!(Claim::take(&b).is_ok());
    }
}
