//! A key the bridges of one swarm share (`--key-file`): every batch they send carries an
//! HMAC-SHA256 tag over the zenoh key it is published under, the sender's nonce and sequence
//! number, and its bytes, and a batch whose tag does not check is dropped before it is decoded.
//! Whoever does not hold the key can then neither pass for a host nor alter what a host sends,
//! and a batch it saw and sends again is dropped too: each sender (one nonce, drawn at start)
//! numbers its batches, and a receiver takes each number of a nonce once, in increasing order.
//! What is not defended: a batch of a sender whose nonce this receiver never saw (one recorded
//! before this receiver started) is taken once; the world's host ignores what belongs to
//! another session.

use std::collections::{HashMap, VecDeque};
use std::os::unix::fs::PermissionsExt as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use hmac::{Hmac, Mac as _};
use sha2::Sha256;

type Tagger = Hmac<Sha256>;

/// Bytes of a tag.
pub const TAG: usize = 32;
/// Bytes of the nonce and the sequence number after the tag.
const STAMP: usize = 16;
/// Senders' nonces a receiver remembers per key expression: a restarted sender has a new one.
const NONCES_KEPT: usize = 1024;
/// The shortest key taken: 128 bits.
const MIN_KEY: usize = 16;
/// The longest key file read.
const MAX_KEY: u64 = 4096;

/// The shared key, with this process's nonce and count as a sender and, as a receiver, the last
/// number taken of each sender.
#[derive(Clone)]
pub struct SharedKey(Arc<[u8]>, Arc<Stamps>);

struct Stamps {
    nonce: u64,
    sent: AtomicU64,
    /// Per key expression: each sender's nonce and the last number taken from it, oldest first.
    taken: Mutex<HashMap<String, VecDeque<(u64, u64)>>>,
}

impl Stamps {
    fn new() -> Self {
        Self {
            nonce: fresh_nonce(),
            sent: AtomicU64::new(0),
            taken: Mutex::new(HashMap::new()),
        }
    }

    /// Whether number `seq` of sender `nonce` under `key_expr` is new; if so it is taken.
    fn take(&self, key_expr: &str, nonce: u64, seq: u64) -> bool {
        let mut taken = self
            .taken
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let senders = taken.entry(key_expr.to_owned()).or_default();
        match senders.iter().position(|&(n, _)| n == nonce) {
            Some(i) if senders[i].1 >= seq => false,
            Some(i) => {
                senders.remove(i);
                senders.push_back((nonce, seq));
                true
            }
            None => {
                if senders.len() >= NONCES_KEPT {
                    senders.pop_front();
                }
                senders.push_back((nonce, seq));
                true
            }
        }
    }
}

/// A nonce no other run of a sender had: from the kernel's random source, or, were it missing,
/// from the clock and the pid.
fn fresh_nonce() -> u64 {
    use std::io::Read as _;
    let mut bytes = [0u8; 8];
    let read = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if read.is_ok() {
        return u64::from_le_bytes(bytes);
    }
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    #[allow(clippy::cast_possible_truncation)] // the low bits of the clock are what varies
    let now = now as u64;
    now ^ u64::from(std::process::id()).rotate_left(40)
}

impl std::fmt::Debug for SharedKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SharedKey(…)")
    }
}

impl SharedKey {
    /// Reads the key in the file at `path`: a regular file that only its owner may read, of 16
    /// to 4,096 bytes (one trailing newline is not part of the key).
    pub fn read(path: &Path) -> Result<Self, String> {
        let shown = path.display();
        let meta = std::fs::metadata(path).map_err(|e| format!("--key-file {shown}: {e}"))?;
        if !meta.is_file() {
            return Err(format!("--key-file {shown}: not a regular file"));
        }
        let mode = meta.permissions().mode() & 0o777;
        if mode & (0o070 | 0o007) != 0 {
            return Err(format!(
                "--key-file {shown}: others may read it (mode {mode:o}); chmod 600 it"
            ));
        }
        if meta.len() > MAX_KEY {
            return Err(format!(
                "--key-file {shown}: {} bytes is no key (at most {MAX_KEY})",
                meta.len()
            ));
        }
        let mut bytes = std::fs::read(path).map_err(|e| format!("--key-file {shown}: {e}"))?;
        if bytes.last() == Some(&b'\n') {
            bytes.pop();
        }
        if bytes.len() < MIN_KEY {
            return Err(format!(
                "--key-file {shown}: {} bytes is too short a key (at least {MIN_KEY}; `head -c 32 /dev/urandom | base64 > FILE` makes one)",
                bytes.len()
            ));
        }
        Ok(Self(bytes.into(), Arc::new(Stamps::new())))
    }

    fn tagger(&self, key_expr: &str) -> Tagger {
        // Any key length is taken by HMAC; the length was checked above.
        let mut mac = Tagger::new_from_slice(&self.0).unwrap_or_else(|_| unreachable!());
        mac.update(key_expr.as_bytes());
        mac.update(&[0]);
        mac
    }

    /// `batch` with its tag, this sender's nonce and the batch's number in front, for
    /// publishing under `key_expr`.
    pub fn seal(&self, key_expr: &str, batch: &[u8]) -> Vec<u8> {
        let seq = self.1.sent.fetch_add(1, Ordering::Relaxed) + 1;
        let mut stamped = Vec::with_capacity(STAMP + batch.len());
        stamped.extend_from_slice(&self.1.nonce.to_le_bytes());
        stamped.extend_from_slice(&seq.to_le_bytes());
        stamped.extend_from_slice(batch);
        let mut mac = self.tagger(key_expr);
        mac.update(&stamped);
        let mut out = mac.finalize().into_bytes().to_vec();
        out.extend_from_slice(&stamped);
        out
    }

    /// The batch in `payload`, received under `key_expr`, if its tag checks and its sender's
    /// number is one not taken before.
    pub fn open<'a>(&self, key_expr: &str, payload: &'a [u8]) -> Option<&'a [u8]> {
        let (tag, stamped) = payload.split_at_checked(TAG)?;
        let mut mac = self.tagger(key_expr);
        mac.update(stamped);
        mac.verify_slice(tag).ok()?;
        let (stamp, batch) = stamped.split_at_checked(STAMP)?;
        let word = |i: usize| u64::from_le_bytes(stamp[i..i + 8].try_into().unwrap_or([0; 8]));
        self.1.take(key_expr, word(0), word(8)).then_some(batch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(bytes: &[u8]) -> SharedKey {
        SharedKey(bytes.into(), Arc::new(Stamps::new()))
    }

    #[test]
    fn issue_21_a_batch_sent_again_is_dropped_and_a_restarted_sender_is_heard() {
        let bytes = b"0123456789abcdef0123";
        let (sender, receiver) = (key(bytes), key(bytes));
        let at = "swarm/s/bridge/up/b";
        let first = sender.seal(at, b"pause");
        let second = sender.seal(at, b"resume");
        assert_eq!(receiver.open(at, &first), Some(&b"pause"[..]));
        // The same batch again, or an older one after a newer: dropped.
        assert_eq!(receiver.open(at, &first), None);
        assert_eq!(receiver.open(at, &second), Some(&b"resume"[..]));
        assert_eq!(receiver.open(at, &first), None);
        assert_eq!(receiver.open(at, &second), None);
        // A sender that starts again draws a new nonce and is heard from its first batch.
        let again = key(bytes);
        assert_eq!(
            receiver.open(at, &again.seal(at, b"hello")),
            Some(&b"hello"[..])
        );
        // The stamp is under the tag: a changed number fails the check.
        let mut renumbered = sender.seal(at, b"stop");
        renumbered[TAG + 8] ^= 1;
        assert_eq!(receiver.open(at, &renumbered), None);
    }

    #[test]
    fn a_sealed_batch_opens_only_with_its_key_and_under_its_key_expression() {
        let k = key(b"0123456789abcdef0123");
        let sealed = k.seal("swarm/s/bridge/up/b", b"batch");
        assert_eq!(k.open("swarm/s/bridge/up/b", &sealed), Some(&b"batch"[..]));
        // Another host's key expression, another key, a changed byte, a cut tag: refused.
        assert_eq!(k.open("swarm/s/bridge/up/c", &sealed), None);
        assert_eq!(
            key(b"0123456789abcdef0124").open("swarm/s/bridge/up/b", &sealed),
            None
        );
        let mut changed = sealed.clone();
        *changed.last_mut().unwrap() ^= 1;
        assert_eq!(k.open("swarm/s/bridge/up/b", &changed), None);
        assert_eq!(k.open("swarm/s/bridge/up/b", &sealed[..TAG - 1]), None);
        assert_eq!(k.open("swarm/s/bridge/up/b", b"batch"), None);
    }

    #[test]
    fn key_files_are_checked() {
        let dir = std::env::temp_dir().join(format!("swarm-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = |name: &str, bytes: &[u8], mode: u32| {
            let p = dir.join(name);
            std::fs::write(&p, bytes).unwrap();
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
            p
        };
        let good = file("good", b"0123456789abcdef\n", 0o600);
        assert_eq!(&*SharedKey::read(&good).unwrap().0, b"0123456789abcdef");
        for (p, needle) in [
            (file("open", b"0123456789abcdef", 0o644), "chmod 600"),
            (file("short", b"0123456789abcde\n", 0o600), "too short"),
            (dir.clone(), "not a regular file"),
        ] {
            let e = SharedKey::read(&p).unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
