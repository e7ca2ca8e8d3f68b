//! Domains: independent iceoryx2 worlds on one host. Each swarm of each domain has its own file
//! prefix and directory in `/dev/shm`, and each domain its own namespace of claims, so two
//! "hosts" can live on one machine without seeing each other's shared memory (what a bridge
//! between hosts is tested with). The default is the host's single domain.
//!
//! A process lives in one domain: its `main` selects it once, from `--domain`, before it opens
//! anything; every node, service, claim and clean-up of the process then uses it. The
//! configuration is built here, never read from a `config/iceoryx2.toml` that happens to lie in
//! the working directory.

use std::path::Path;
use std::sync::OnceLock;

use iceoryx2::prelude::{FileName, SemanticString as _};

use crate::error::{IpcError, Result};
use crate::generation::{DirLock, Generation};
use crate::wire::service_names::SwarmName;

static DOMAIN: OnceLock<String> = OnceLock::new();

/// Longest domain name (it becomes part of every file name).
pub const MAX_DOMAIN: usize = 32;

/// A domain name that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("domain '{0}' is not allowed: use 1 to {MAX_DOMAIN} characters from a-z A-Z 0-9 and -")]
pub struct DomainNameError(pub String);

/// Checks a domain name.
pub fn validate(name: &str) -> std::result::Result<(), DomainNameError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_DOMAIN
        && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(DomainNameError(name.to_owned()))
    }
}

/// Puts this process in domain `name` (`None`: the host's single domain). Call once, before
/// any port is opened; a second call with another name is refused.
pub fn select(name: Option<&str>) -> Result<()> {
    let name = name.unwrap_or_default();
    if !name.is_empty() {
        validate(name).map_err(|e| IpcError::BadDomain(e.to_string()))?;
    }
    let chosen = DOMAIN.get_or_init(|| name.to_owned());
    if chosen == name {
        Ok(())
    } else {
        Err(IpcError::BadDomain(format!(
            "domain '{name}' asked for after this process joined domain '{chosen}'"
        )))
    }
}

/// This process's domain ("" for the host's single domain).
pub fn current() -> &'static str {
    DOMAIN.get().map_or("", String::as_str)
}

/// The key of swarm `swarm` of this user in this process's domain: FNV-1a of the user, the
/// domain and the name (two users' swarms of one name are two swarms).
fn swarm_key(swarm: &SwarmName) -> u64 {
    let uid = rustix::process::geteuid().as_raw();
    let key = swarm_common::run::digest::fnv1a(None, &uid.to_le_bytes());
    let key = swarm_common::run::digest::fnv1a(Some(key), current().as_bytes());
    let key = swarm_common::run::digest::fnv1a(Some(key), b"\0");
    swarm_common::run::digest::fnv1a(Some(key), swarm.as_str().as_bytes())
}

/// The file prefix of swarm `swarm` in this process's domain: `sw-<16 hex digits>-<swarm>_`.
/// The digits (`swarm_key`) come first and have one length, so no swarm's prefix is the start
/// of another's (`a` and `a_b`); the name keeps `/dev/shm` readable.
pub fn file_prefix(swarm: &SwarmName) -> String {
    format!("sw-{:016x}-{swarm}_", swarm_key(swarm))
}

/// Where iceoryx2 keeps swarm `swarm`'s node and service files, and the swarm keeps its
/// claims: a directory of its own in the user's ([`crate::private`]),
/// `/dev/shm/swarm-<uid>/sw-<16 hex digits>/`. On tmpfs, because iceoryx2 makes a dozen small files per
/// process and a filesystem on disk made that most of a large swarm's start (at 256 agents,
/// two thirds of an agent's start-up CPU went to ext4 allocating inodes under `/tmp`; 1.9–2.8 s
/// from the command to the first tick there, 1.2 s here, alternating on one loaded machine).
/// Short, because iceoryx2 paths end at 255 bytes and the file names in it carry the prefix.
pub fn root_dir(swarm: &SwarmName) -> Result<String> {
    let private = crate::private::dir().map_err(IpcError::Private)?;
    Ok(format!(
        "{}/sw-{:016x}/",
        private.display(),
        swarm_key(swarm)
    ))
}

/// The iceoryx2 configuration of swarm `swarm` in this process's domain, in generation
/// `generation`: iceoryx2's defaults, with the swarm's own file prefix ([`file_prefix`] and the
/// generation's tag, see [`crate::generation`]) and directory ([`root_dir`]).
///
/// Every swarm is an iceoryx2 world of its own. iceoryx2 lists its nodes by reading its node
/// directory and looking at every entry, whenever a world's node is made and whenever `clean`
/// looks; with one prefix and one directory for the host, a 4-robot swarm started beside a
/// 1,024-robot one paid for 4,000 nodes on every scan (16 s for a 100-step run, and 12,000
/// `stat`s at a start even with a prefix of its own). A process that does not use this
/// configuration (a stray, or iceoryx2's own tools with their defaults) does not see the swarm.
fn config_of(swarm: &SwarmName, generation: Generation) -> Result<iceoryx2::config::Config> {
    let mut config = iceoryx2::config::Config::default();
    let prefix = format!("{}{}", file_prefix(swarm), generation.tag());
    config.global.prefix = FileName::new(prefix.as_bytes())
        .map_err(|e| IpcError::Private(format!("{prefix} is no iceoryx2 file name: {e:?}")))?;
    let root = root_dir(swarm)?;
    let root = iceoryx2::prelude::Path::new(root.as_bytes())
        .map_err(|e| IpcError::Private(format!("{root} is no iceoryx2 path: {e:?}")))?;
    config.global.set_root_path(&root);
    Ok(config)
}

/// The configuration of swarm `swarm` and the lock that keeps its generation while the caller
/// makes its node (drop it once the node is made); the swarm's generation is drawn if it has
/// none yet (see [`crate::generation`]). Every node of a swarm is made under it: a node made
/// after the lock was let go may be in a generation a clean-up has removed meanwhile (the
/// tests' forger once made its node so, and never found the world it was to forge for).
pub fn enter(swarm: &SwarmName) -> Result<(iceoryx2::config::Config, DirLock)> {
    let (generation, held) = crate::generation::enter(Path::new(&root_dir(swarm)?))?;
    Ok((config_of(swarm, generation)?, held))
}

/// The configuration of swarm `swarm` as it is, without drawing a generation: `None` if the
/// swarm has none (no node of it can then be found).
pub(crate) fn existing_config(swarm: &SwarmName) -> Result<Option<iceoryx2::config::Config>> {
    crate::generation::read(Path::new(&root_dir(swarm)?))?
        .map(|g| config_of(swarm, g))
        .transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> SwarmName {
        SwarmName::new(s).unwrap()
    }

    #[test]
    fn no_swarms_prefix_begins_another_swarms() {
        let (a, ab) = (file_prefix(&name("a")), file_prefix(&name("a_b")));
        assert!(!ab.starts_with(&a) && !a.starts_with(&ab), "{a} {ab}");
        assert_eq!(a.len(), "sw-0123456789abcdef-a_".len());
        assert!(a.ends_with("-a_") && ab.ends_with("-a_b_"));
        let longest = file_prefix(&name(
            &"x".repeat(crate::wire::service_names::MAX_SWARM_NAME),
        ));
        assert!(FileName::new(longest.as_bytes()).is_ok(), "{longest}");
    }

    #[test]
    fn the_longest_path_iceoryx2_makes_fits_its_limit() {
        // iceoryx2 panics on a path past 255 bytes. Its longest: a node's service tag, under
        // the directory of the largest uid in its last slot, the longest swarm name, the
        // generation's tag, a 39-digit node id and a 40-digit service hash; and a connection
        // in `/dev/shm`, named by two 39-digit port ids.
        let prefix = format!(
            "{}{:08x}_",
            file_prefix(&name(
                &"x".repeat(crate::wire::service_names::MAX_SWARM_NAME)
            )),
            u32::MAX
        );
        let id = u128::MAX.to_string();
        let hash = "f".repeat(40);
        let tag = format!(
            "/dev/shm/swarm-{}.1023/sw-{:016x}/nodes/{id}/{prefix}{hash}.service_tag",
            u32::MAX,
            u64::MAX
        );
        let connection = format!("/dev/shm/{prefix}{hash}_{id}_{id}.connection");
        for path in [tag, connection] {
            assert!(path.len() <= 255, "{} bytes: {path}", path.len());
        }
    }

    #[test]
    fn domain_names_are_checked() {
        assert!(validate("host-b").is_ok());
        for bad in ["", "a/b", "a b", "a_b", &"x".repeat(33)] {
            assert!(validate(bad).is_err(), "{bad}");
        }
    }
}
