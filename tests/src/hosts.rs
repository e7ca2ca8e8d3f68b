//! Two hosts for the bridge tests, and a link between them that a test can cut and restore.
//!
//! Where this process may make network namespaces (it runs as root, with `ip`), the two hosts
//! are two namespaces of their own joined by a veth pair, with addresses that exist only inside
//! them; a cut is `ip link set … down`, which the far side sees as silence, as it would a radio
//! out of range. Elsewhere both hosts are this machine's loopback, and the far bridge connects
//! through a relay in the test process that, when cut, drops what it carries and every new
//! connection: the same silence, made one layer up. The namespaces are removed, and the relay
//! stopped, however the test ends.

use std::io::{Read as _, Write as _};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// The addresses of the two ends of the veth pair (a /30 of their own: nothing else has them,
/// and they exist only inside the namespaces).
const HOME_ADDR: &str = "10.213.0.1";
const FAR_ADDR: &str = "10.213.0.2";

/// Set to make the tests use the loopback relay even where namespaces can be made.
pub const LOOPBACK_ENV: &str = "SWARM_TEST_LOOPBACK_CUT";

/// The world's host and a far host.
pub struct Hosts {
    kind: Kind,
    /// The port the world's host bridge listens on.
    port: u16,
}

enum Kind {
    /// Both on loopback, the link not cuttable.
    Loopback,
    /// Two namespaces and their veth pair.
    Namespaces {
        home: String,
        far: String,
        veth: String,
    },
    /// Both on loopback, through a relay that can be cut.
    Relay(Relay),
}

impl Hosts {
    /// Both hosts on this machine's loopback, joined directly.
    pub fn loopback(port: u16) -> Self {
        Self {
            kind: Kind::Loopback,
            port,
        }
    }

    /// Two hosts whose link can be cut: namespaces where they can be made, else the loopback
    /// relay (said in one line on stderr).
    pub fn parted(port: u16) -> Self {
        if std::env::var_os(LOOPBACK_ENV).is_some() {
            eprintln!(
                "{LOOPBACK_ENV} is set: the link runs over loopback, cut by the test's relay"
            );
        } else {
            match namespaces(port) {
                Ok(hosts) => return hosts,
                Err(why) => eprintln!(
                    "network namespaces cannot be made here ({why}): the link runs over loopback, cut by the test's relay"
                ),
            }
        }
        Self {
            kind: Kind::Relay(Relay::start(port)),
            port,
        }
    }

    /// Whether the hosts are network namespaces.
    pub fn are_namespaces(&self) -> bool {
        matches!(self.kind, Kind::Namespaces { .. })
    }

    /// A command that runs `program` on the world's host.
    pub fn home(&self, program: &Path) -> Command {
        on(self.home_ns(), program)
    }

    /// A command that runs `program` on the far host.
    pub fn far(&self, program: &Path) -> Command {
        on(self.far_ns(), program)
    }

    /// What to put before a shell command to run it on the far host.
    pub fn far_prefix(&self) -> String {
        self.far_ns()
            .map(|ns| format!("ip netns exec {ns} "))
            .unwrap_or_default()
    }

    fn home_ns(&self) -> Option<&str> {
        match &self.kind {
            Kind::Namespaces { home, .. } => Some(home),
            _ => None,
        }
    }

    fn far_ns(&self) -> Option<&str> {
        match &self.kind {
            Kind::Namespaces { far, .. } => Some(far),
            _ => None,
        }
    }

    /// Where the world's host bridge listens.
    pub fn listen(&self) -> String {
        match &self.kind {
            Kind::Namespaces { .. } => format!("tcp/{HOME_ADDR}:{}", self.port),
            _ => format!("tcp/127.0.0.1:{}", self.port),
        }
    }

    /// Whether the listening endpoint is beyond loopback (the bridge wants `--allow-remote`).
    pub fn listens_beyond_loopback(&self) -> bool {
        self.are_namespaces()
    }

    /// Where the far bridge connects.
    pub fn connect(&self) -> String {
        match &self.kind {
            Kind::Namespaces { .. } => format!("tcp/{HOME_ADDR}:{}", self.port),
            Kind::Relay(r) => format!("tcp/127.0.0.1:{}", r.port),
            Kind::Loopback => format!("tcp/127.0.0.1:{}", self.port),
        }
    }

    /// Cuts the link: from now on nothing crosses, and neither side is told.
    pub fn cut(&self) {
        self.set_link(false);
    }

    /// Restores the link.
    pub fn restore(&self) {
        self.set_link(true);
    }

    fn set_link(&self, up: bool) {
        match &self.kind {
            Kind::Loopback => panic!("a loopback link is not cuttable: use Hosts::parted"),
            Kind::Namespaces { home, veth, .. } => {
                let state = if up { "up" } else { "down" };
                ip(&["-n", home, "link", "set", &format!("{veth}h"), state])
                    .unwrap_or_else(|e| panic!("setting the link {state}: {e}"));
            }
            Kind::Relay(r) => r.cut.store(!up, Ordering::SeqCst),
        }
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        match &mut self.kind {
            Kind::Loopback => {}
            // Deleting a namespace destroys the veth end in it, and with it the pair.
            Kind::Namespaces { home, far, .. } => {
                for ns in [home, far] {
                    let _ = ip(&["netns", "del", ns]);
                }
            }
            Kind::Relay(r) => r.stop(),
        }
    }
}

/// A command that runs `program` in namespace `ns` (or here).
fn on(ns: Option<&str>, program: &Path) -> Command {
    match ns {
        Some(ns) => {
            let mut cmd = Command::new("ip");
            cmd.args(["netns", "exec", ns]).arg(program);
            cmd
        }
        None => Command::new(program),
    }
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// Two namespaces named after this process (interface names have at most 15 bytes), joined
/// by a veth pair `<veth>h` (world's host) – `<veth>f` (far host). Whatever was made is removed
/// if a step fails.
fn namespaces(port: u16) -> Result<Hosts, String> {
    static N: AtomicU32 = AtomicU32::new(0);
    let tag = format!(
        "{:x}x{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    let (home, far, veth) = (format!("swh{tag}"), format!("swf{tag}"), format!("sv{tag}"));
    ip(&["netns", "add", &home])?;
    // From here on its drop removes what was made, whatever fails next.
    let made = Hosts {
        kind: Kind::Namespaces {
            home: home.clone(),
            far: far.clone(),
            veth: veth.clone(),
        },
        port,
    };
    ip(&["netns", "add", &far])?;
    let (vh, vf) = (format!("{veth}h"), format!("{veth}f"));
    ip(&["link", "add", &vh, "type", "veth", "peer", "name", &vf])?;
    let steps: [&[&str]; 8] = [
        &["link", "set", &vh, "netns", &home],
        &["link", "set", &vf, "netns", &far],
        &[
            "-n",
            &home,
            "addr",
            "add",
            &format!("{HOME_ADDR}/30"),
            "dev",
            &vh,
        ],
        &[
            "-n",
            &far,
            "addr",
            "add",
            &format!("{FAR_ADDR}/30"),
            "dev",
            &vf,
        ],
        &["-n", &home, "link", "set", &vh, "up"],
        &["-n", &far, "link", "set", &vf, "up"],
        &["-n", &home, "link", "set", "lo", "up"],
        &["-n", &far, "link", "set", "lo", "up"],
    ];
    for step in steps {
        if let Err(e) = ip(step) {
            // Not yet moved into a namespace, the pair is in this one.
            let _ = ip(&["link", "del", &vh]);
            return Err(e);
        }
    }
    Ok(made)
}

/// A TCP relay on loopback from a port of its own to the bridge's; cut, it discards what it
/// carries and closes every new connection at once.
struct Relay {
    port: u16,
    cut: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Relay {
    fn start(target: u16) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port for the relay");
        listener.set_nonblocking(true).expect("non-blocking accept");
        let port = listener.local_addr().expect("relay address").port();
        let cut = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let (c, s) = (cut.clone(), stop.clone());
        let accept = std::thread::spawn(move || {
            let mut pumps = Vec::new();
            while !s.load(Ordering::SeqCst) {
                match listener.accept() {
                    Ok((inbound, _)) if c.load(Ordering::SeqCst) => drop(inbound),
                    Ok((inbound, _)) => {
                        let Ok(outbound) = TcpStream::connect(("127.0.0.1", target)) else {
                            continue;
                        };
                        // Zenoh sends each tick at once; Nagle's wait would hold it here.
                        let _ = inbound.set_nodelay(true);
                        let _ = outbound.set_nodelay(true);
                        for (from, to) in [
                            (inbound.try_clone(), outbound.try_clone()),
                            (Ok(outbound), Ok(inbound)),
                        ] {
                            if let (Ok(from), Ok(to)) = (from, to) {
                                let (c, s) = (c.clone(), s.clone());
                                pumps.push(std::thread::spawn(move || pump(from, to, &c, &s)));
                            }
                        }
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                }
            }
            for p in pumps {
                let _ = p.join();
            }
        });
        Self {
            port,
            cut,
            stop,
            threads: vec![accept],
        }
    }

    fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// Copies `from` to `to` until either closes or the relay stops. Once cut, a connection stays
/// silent for good (what is read is dropped): a stream with a hole in it would carry garbage.
fn pump(mut from: TcpStream, mut to: TcpStream, cut: &AtomicBool, stop: &AtomicBool) {
    let _ = from.set_read_timeout(Some(Duration::from_millis(20)));
    let mut buf = vec![0u8; 64 << 10];
    let mut dead = false;
    while !stop.load(Ordering::SeqCst) {
        dead |= cut.load(Ordering::SeqCst);
        match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) if !dead => {
                if to.write_all(&buf[..n]).is_err() {
                    break;
                }
            }
            Ok(_) => {}
            // A read with a timeout is never restarted after a signal handler (signal(7)):
            // an interrupted read is not a closed connection.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) => {}
            Err(_) => break,
        }
    }
    let _ = to.shutdown(Shutdown::Both);
    let _ = from.shutdown(Shutdown::Both);
}
