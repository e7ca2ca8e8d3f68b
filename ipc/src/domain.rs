//! Domains: independent iceoryx2 worlds on one host. Each domain has its own file prefix in
//! `/dev/shm` and `/tmp/iceoryx2`, and its own namespace of claims, so two "hosts" can live on
//! one machine without seeing each other's shared memory (what a bridge between hosts is tested
//! with). The default is the host's single domain.
//!
//! A process lives in one domain: its `main` selects it once, from `--domain`, before it opens
//! anything; every node, service, claim and clean-up of the process then uses it. The
//! configuration is built here, never read from a `config/iceoryx2.toml` that happens to lie in
//! the working directory.

use std::sync::OnceLock;

use iceoryx2::prelude::{FileName, SemanticString as _};

use crate::error::{IpcError, Result};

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

/// The iceoryx2 configuration of this process's domain: iceoryx2's defaults, with the domain's
/// file prefix.
pub(crate) fn iceoryx2_config() -> iceoryx2::config::Config {
    let mut config = iceoryx2::config::Config::default();
    let domain = current();
    if !domain.is_empty()
        && let Ok(prefix) = FileName::new(format!("iox2-{domain}_").as_bytes())
    {
        config.global.prefix = prefix;
    }
    config
}

/// The claim name of `name` in this process's domain.
pub(crate) fn claim_name(name: &str) -> String {
    match current() {
        "" => name.to_owned(),
        d => format!("{d}:{name}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_names_are_checked() {
        assert!(validate("host-b").is_ok());
        for bad in ["", "a/b", "a b", "a_b", &"x".repeat(33)] {
            assert!(validate(bad).is_err(), "{bad}");
        }
    }
}
