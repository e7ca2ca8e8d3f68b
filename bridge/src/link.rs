//! The network side: one zenoh session per bridge, endpoints explicit and scouting off, one
//! publisher per direction (reliable, blocking when congested, sent at once rather than batched
//! by zenoh) and liveliness tokens for host presence.

use std::time::Duration;

use swarm_ipc::wire::service_names::SwarmName;
use zenoh::Wait as _;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};

/// Batches that fail the key check are shown this many times, then counted.
const REJECTIONS_SHOWN: u64 = 5;

/// How a bridge reaches the others.
#[derive(Clone, Debug)]
pub enum Side {
    /// On the world's host: listen here.
    Listen(String),
    /// On a far host: connect to the world's host here.
    Connect(String),
}

/// Checks an endpoint: `tcp/HOST:PORT`, the only transport this build carries.
pub fn check_endpoint(e: &str) -> Result<(), String> {
    let parsed: zenoh::config::EndPoint = e
        .parse()
        .map_err(|err| format!("endpoint '{e}' is not valid: {}", plain(&err)))?;
    if parsed.protocol().as_str() != "tcp" {
        return Err(format!(
            "endpoint '{e}': only tcp/HOST:PORT is supported (this build carries TCP only)"
        ));
    }
    let addr = parsed.address();
    let addr = addr.as_str();
    let port_ok = addr
        .rsplit_once(':')
        .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok());
    if !port_ok {
        return Err(format!("endpoint '{e}' needs HOST:PORT after tcp/"));
    }
    Ok(())
}

/// Whether endpoint `e` (one [`check_endpoint`] accepts) can be reached from this machine
/// only: a loopback address or `localhost`.
pub fn is_loopback(e: &str) -> bool {
    let Ok(parsed) = e.parse::<zenoh::config::EndPoint>() else {
        return false;
    };
    let address = parsed.address();
    let addr = address.as_str();
    let host = addr.rsplit_once(':').map_or(addr, |(h, _)| h);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// Checks a host name: it becomes part of zenoh key expressions.
pub fn check_host(h: &str) -> Result<(), String> {
    let ok = !h.is_empty()
        && h.len() <= swarm_ipc::wire::agent_to_world::MAX_HOST_NAME
        && h.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "host name '{h}' is not allowed: use 1 to 32 characters from a-z A-Z 0-9 - _ ."
        ))
    }
}

/// A bridge's connection to the others.
pub struct Link {
    session: zenoh::Session,
    out: Publisher<'static>,
    inbox: Subscriber<FifoChannelHandler<Sample>>,
    presence: Subscriber<FifoChannelHandler<Sample>>,
    _token: LivelinessToken,
    /// The swarm's shared key, when the bridges have one.
    key: Option<crate::key::SharedKey>,
    /// Batches that failed the key check.
    rejected: std::cell::Cell<u64>,
}

/// What went wrong on the network side (the bridge exits 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct LinkError(String);

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> LinkError + '_ {
    move |e| LinkError(format!("{what}: {}", plain(&e)))
}

/// A zenoh error as one line for a user: without the source location zenoh appends.
fn plain(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let line = text.lines().next().unwrap_or_default();
    match line.find(" at /") {
        Some(cut) => line[..cut].trim_end_matches('.').to_owned(),
        None => line.to_owned(),
    }
}

impl Link {
    /// Opens the session. The world's host publishes down and hears every far host; a far
    /// host publishes up under its name and hears the world's host.
    /// A far host tries to reach the world's host for up to `wait`.
    pub fn open(
        side: &Side,
        swarm: &SwarmName,
        host: &str,
        wait: Duration,
    ) -> Result<Self, LinkError> {
        let mut config = zenoh::Config::default();
        let set = |c: &mut zenoh::Config, k: &str, v: &str| {
            c.insert_json5(k, v)
                .map_err(|e| LinkError(format!("zenoh setting {k}: {}", plain(&e))))
        };
        set(&mut config, "scouting/multicast/enabled", "false")?;
        set(&mut config, "scouting/gossip/enabled", "false")?;
        // A lost host shows within about a second, not zenoh's default ten.
        set(&mut config, "transport/link/tx/lease", "1000")?;
        set(&mut config, "adminspace/enabled", "false")?;
        let root = format!("swarm/{swarm}/bridge");
        let (out_key, in_key, token, watch) = match side {
            Side::Listen(endpoint) => {
                set(&mut config, "mode", "\"peer\"")?;
                set(
                    &mut config,
                    "listen/endpoints",
                    &format!("[\"{endpoint}\"]"),
                )?;
                set(&mut config, "listen/exit_on_failure", "true")?;
                set(&mut config, "connect/endpoints", "[]")?;
                (
                    format!("{root}/down"),
                    format!("{root}/up/*"),
                    format!("{root}/alive/world"),
                    format!("{root}/alive/host/*"),
                )
            }
            Side::Connect(endpoint) => {
                set(&mut config, "mode", "\"client\"")?;
                set(
                    &mut config,
                    "connect/endpoints",
                    &format!("[\"{endpoint}\"]"),
                )?;
                set(&mut config, "connect/exit_on_failure", "true")?;
                let ms = wait.as_millis().max(1).to_string();
                set(&mut config, "connect/timeout_ms", &ms)?;
                // After a cut, try the world's host every second (zenoh's default backs off to
                // four): a link that is back is used within a second.
                set(
                    &mut config,
                    "connect/retry",
                    "{period_init_ms: 500, period_max_ms: 1000, period_increase_factor: 2}",
                )?;
                (
                    format!("{root}/up/{host}"),
                    format!("{root}/down"),
                    format!("{root}/alive/host/{host}"),
                    format!("{root}/alive/world"),
                )
            }
        };
        let what = match side {
            Side::Listen(e) => format!("cannot listen on {e}"),
            Side::Connect(e) => format!("cannot reach the world's host at {e}"),
        };
        let session = zenoh::open(config).wait().map_err(zerr(&what))?;
        let inbox = session
            .declare_subscriber(in_key)
            .with(zenoh::handlers::FifoChannel::new(1 << 14))
            .wait()
            .map_err(zerr("subscribe"))?;
        let presence = session
            .liveliness()
            .declare_subscriber(watch)
            .history(true)
            .with(zenoh::handlers::FifoChannel::new(256))
            .wait()
            .map_err(zerr("watch hosts"))?;
        let out = session
            .declare_publisher(out_key)
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(zerr("publish"))?;
        let token = session
            .liveliness()
            .declare_token(token)
            .wait()
            .map_err(zerr("declare presence"))?;
        Ok(Self {
            session,
            out,
            inbox,
            presence,
            _token: token,
            key: None,
            rejected: std::cell::Cell::new(0),
        })
    }

    /// Signs every batch sent with `key` and takes only batches whose tag checks with it.
    #[must_use]
    pub fn with_key(mut self, key: Option<crate::key::SharedKey>) -> Self {
        self.key = key;
        self
    }

    /// Sends a batch (nothing if it is empty).
    pub fn send<T: bincode::Encode>(&self, batch: &mut Vec<T>) -> Result<(), LinkError> {
        if batch.is_empty() {
            return Ok(());
        }
        let mut bytes = crate::hop::encode(batch);
        batch.clear();
        if let Some(key) = &self.key {
            bytes = key.seal(self.out.key_expr().as_str(), &bytes);
        }
        self.out.put(bytes).wait().map_err(zerr("send"))
    }

    /// The next batch received within `timeout`, with the last chunk of its key (the far
    /// host's name, on the world's host). Undecodable batches are reported and skipped.
    pub fn recv<T: bincode::Decode<()>>(
        &self,
        timeout: Duration,
    ) -> Result<Option<(String, Vec<T>)>, LinkError> {
        let got = if timeout.is_zero() {
            self.inbox.try_recv()
        } else {
            self.inbox.recv_timeout(timeout)
        };
        let Some(sample) = got.map_err(zerr("receive"))? else {
            return Ok(None);
        };
        let from = last_chunk(sample.key_expr().as_str());
        let payload = sample.payload().to_bytes();
        let bytes = match &self.key {
            None => &payload[..],
            Some(key) => {
                let Some(batch) = key.open(sample.key_expr().as_str(), &payload) else {
                    let n = self.rejected.get() + 1;
                    self.rejected.set(n);
                    if n <= REJECTIONS_SHOWN {
                        swarm_common::eline!(
                            "swarm-bridge: ignored a batch from '{from}' that fails the shared key's check{}",
                            if n == REJECTIONS_SHOWN {
                                " (further ones are counted, not shown)"
                            } else {
                                ""
                            }
                        );
                    }
                    return Ok(Some((from, Vec::new())));
                };
                batch
            }
        };
        match crate::hop::decode(bytes) {
            Ok(batch) => Ok(Some((from, batch))),
            Err(why) => {
                swarm_common::eline!("swarm-bridge: ignored a batch from '{from}': {why}");
                Ok(Some((from, Vec::new())))
            }
        }
    }

    /// Presence changes since the last call: (name, present). On the world's host the names
    /// are far hosts; on a far host the one name is `world`.
    pub fn presence(&self) -> Vec<(String, bool)> {
        let mut out = Vec::new();
        while let Ok(Some(s)) = self.presence.try_recv() {
            out.push((
                last_chunk(s.key_expr().as_str()),
                s.kind() == SampleKind::Put,
            ));
        }
        out
    }

    /// Closes the session after what was sent has left.
    pub fn close(self) {
        if self.rejected.get() > REJECTIONS_SHOWN {
            swarm_common::eline!(
                "swarm-bridge: ignored {} batches that failed the shared key's check",
                self.rejected.get()
            );
        }
        let _ = self.session.close().wait();
    }
}

fn last_chunk(key: &str) -> String {
    key.rsplit('/').next().unwrap_or_default().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_host_names_are_checked() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("tcp/lab-pc:7447").is_ok());
        for bad in [
            "127.0.0.1:7447",
            "udp/127.0.0.1:7447",
            "tcp/127.0.0.1",
            "tcp/:7447",
            "tcp/h:99999",
            "",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
        assert!(check_host("lab-pc_2.local").is_ok());
        for bad in ["", "a/b", "a*", &"x".repeat(33)] {
            assert!(check_host(bad).is_err(), "{bad}");
        }
    }
}
