//! A key the bridges of one swarm share (`--key-file`): every batch they send carries an
//! HMAC-SHA256 tag over the zenoh key it is published under and its bytes, and a batch whose
//! tag does not check is dropped before it is decoded. Whoever does not hold the key can then
//! neither pass for a host nor alter what a host sends; what it can still do is replay a batch
//! it saw, unaltered, on the key it saw it on (the tag carries no sequence number).

use std::os::unix::fs::PermissionsExt as _;
use std::path::Path;
use std::sync::Arc;

use hmac::{Hmac, Mac as _};
use sha2::Sha256;

type Tagger = Hmac<Sha256>;

/// Bytes of a tag.
pub const TAG: usize = 32;
/// The shortest key taken: 128 bits.
const MIN_KEY: usize = 16;
/// The longest key file read.
const MAX_KEY: u64 = 4096;

/// The shared key.
#[derive(Clone)]
pub struct SharedKey(Arc<[u8]>);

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
        Ok(Self(bytes.into()))
    }

    fn tagger(&self, key_expr: &str) -> Tagger {
        // Any key length is taken by HMAC; the length was checked above.
        let mut mac = Tagger::new_from_slice(&self.0).unwrap_or_else(|_| unreachable!());
        mac.update(key_expr.as_bytes());
        mac.update(&[0]);
        mac
    }

    /// `batch` with its tag in front, for publishing under `key_expr`.
    pub fn seal(&self, key_expr: &str, batch: &[u8]) -> Vec<u8> {
        let mut mac = self.tagger(key_expr);
        mac.update(batch);
        let mut out = mac.finalize().into_bytes().to_vec();
        out.extend_from_slice(batch);
        out
    }

    /// The batch in `payload`, received under `key_expr`, if its tag checks.
    pub fn open<'a>(&self, key_expr: &str, payload: &'a [u8]) -> Option<&'a [u8]> {
        let (tag, batch) = payload.split_at_checked(TAG)?;
        let mut mac = self.tagger(key_expr);
        mac.update(batch);
        mac.verify_slice(tag).ok().map(|()| batch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(bytes: &[u8]) -> SharedKey {
        SharedKey(bytes.into())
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
