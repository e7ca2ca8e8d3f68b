//! The user's own directory in `/dev/shm`: where this user's swarms keep their iceoryx2 node and
//! service files and their name claims, out of every other user's reach.
//!
//! `/dev/shm` is writable by everyone, so any fixed name in it can be taken first by another
//! user, and a directory another user made is theirs to read and fill. The directory is
//! `/dev/shm/swarm-<uid>`, mode 0700, owned by the user; when another user made a file or
//! directory of that name first, the next free `swarm-<uid>.<k>` is used instead. Every process
//! of the user picks the same one: the lowest-numbered that is the user's own, found by
//! listing `/dev/shm`, so a squatter that removes its decoy later moves nobody. The sticky bit
//! of `/dev/shm` keeps anyone else from removing or renaming the user's own.
//!
//! It is never removed: like `/run/user/<uid>`, one empty directory per user is what the
//! guarantee costs.

use std::os::unix::fs::{DirBuilderExt as _, MetadataExt as _, PermissionsExt as _};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Where the directories are made.
const BASE: &str = "/dev/shm";
/// How many other users' decoys are stepped over before giving up.
const MAX_SLOTS: u32 = 1024;

/// Permission bits of the group and of everyone else: none may be set.
const GROUP_BITS: u32 = 0o070;
const OTHER_BITS: u32 = 0o007;

static DIR: OnceLock<Result<PathBuf, String>> = OnceLock::new();

/// This user's directory (made on first use), or why there is none, in one line.
pub fn dir() -> Result<&'static Path, String> {
    match DIR.get_or_init(|| resolve(Path::new(BASE), rustix::process::geteuid().as_raw())) {
        Ok(p) => Ok(p.as_path()),
        Err(e) => Err(e.clone()),
    }
}

/// Whether `path` is a directory of `uid`'s that no one else may enter (made so if it is
/// `uid`'s own but too open: a directory of the user's is the user's to fix).
fn is_own(path: &Path, uid: u32) -> bool {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return false;
    };
    if !meta.is_dir() || meta.uid() != uid {
        return false;
    }
    meta.mode() & (GROUP_BITS | OTHER_BITS) == 0
        || std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o700)).is_ok()
}

/// The slot of `name` among `uid`'s candidates: 0 for `swarm-<uid>`, k for `swarm-<uid>.<k>`.
fn slot_of(name: &str, stem: &str) -> Option<u32> {
    let rest = name.strip_prefix(stem)?;
    if rest.is_empty() {
        return Some(0);
    }
    let k = rest.strip_prefix('.')?;
    // One spelling per slot: "01" and "+1" are not slot 1.
    (k.bytes().all(|b| b.is_ascii_digit()) && !k.starts_with('0'))
        .then(|| k.parse().ok())
        .flatten()
}

fn slot_path(base: &Path, stem: &str, k: u32) -> PathBuf {
    if k == 0 {
        base.join(stem)
    } else {
        base.join(format!("{stem}.{k}"))
    }
}

/// Finds (or makes) `uid`'s directory under `base`.
pub(crate) fn resolve(base: &Path, uid: u32) -> Result<PathBuf, String> {
    let stem = format!("swarm-{uid}");
    // A few rounds: another process of the user may make the directory between the look and
    // the `mkdir`, and the next round finds it.
    for _ in 0..8 {
        let entries =
            std::fs::read_dir(base).map_err(|e| format!("cannot list {}: {e}", base.display()))?;
        let mut taken: Vec<u32> = entries
            .filter_map(std::result::Result::ok)
            .filter_map(|e| e.file_name().into_string().ok())
            .filter_map(|n| slot_of(&n, &stem))
            .collect();
        taken.sort_unstable();
        if let Some(&k) = taken
            .iter()
            .find(|&&k| is_own(&slot_path(base, &stem, k), uid))
        {
            return Ok(slot_path(base, &stem, k));
        }
        let Some(free) = (0..MAX_SLOTS).find(|k| taken.binary_search(k).is_err()) else {
            break;
        };
        let path = slot_path(base, &stem, free);
        match std::fs::DirBuilder::new().mode(0o700).create(&path) {
            Ok(()) if is_own(&path, uid) => return Ok(path),
            Ok(()) => {
                return Err(format!(
                    "made {} but it is not a private directory of uid {uid}",
                    path.display()
                ));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(format!("cannot make {}: {e}", path.display())),
        }
    }
    Err(format!(
        "found no directory of uid {uid}'s own under {} (other users hold {stem} and its next {MAX_SLOTS} names)",
        base.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("swarm-private-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn the_directory_is_made_private_and_found_again() {
        let base = scratch("made");
        let uid = rustix::process::geteuid().as_raw();
        let made = resolve(&base, uid).unwrap();
        assert_eq!(made, base.join(format!("swarm-{uid}")));
        let meta = std::fs::metadata(&made).unwrap();
        assert_eq!(meta.mode() & 0o777, 0o700);
        assert_eq!(resolve(&base, uid).unwrap(), made);
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_decoy_is_stepped_over_and_its_removal_moves_nobody() {
        let base = scratch("decoy");
        let uid = rustix::process::geteuid().as_raw();
        // A decoy this user cannot own: a file, and a directory open to all (as another user's
        // would be, it is not private).
        std::fs::write(base.join(format!("swarm-{uid}")), b"").unwrap();
        let got = resolve(&base, uid).unwrap();
        assert_eq!(got, base.join(format!("swarm-{uid}.1")));
        std::fs::remove_file(base.join(format!("swarm-{uid}"))).unwrap();
        assert_eq!(
            resolve(&base, uid).unwrap(),
            got,
            "the lowest of the user's own stays"
        );
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn only_one_spelling_names_a_slot() {
        assert_eq!(slot_of("swarm-7", "swarm-7"), Some(0));
        assert_eq!(slot_of("swarm-7.3", "swarm-7"), Some(3));
        for other in [
            "swarm-70",
            "swarm-7.03",
            "swarm-7.",
            "swarm-7.+1",
            "swarm-7.x",
        ] {
            assert_eq!(slot_of(other, "swarm-7"), None, "{other}");
        }
    }
}
