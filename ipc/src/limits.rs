//! The process limits a swarm needs, raised before anything is opened, or refused in one line
//! that names the limit: a world holds about five descriptors per robot (a pidfd, and the
//! segments and connections of each agent's publisher), 5,207 at 1,024 robots, past the soft
//! limit of 1,024 that many systems start a process with.

use rustix::process::{Resource, Rlimit, getrlimit, setrlimit};

/// Descriptors a world holds per robot, with room to spare (5.1 measured at 1,024 robots).
pub const WORLD_FDS_PER_ROBOT: u64 = 6;

/// Descriptors an agent of the mesh holds per peer (3.5 measured at 256 robots).
pub const MESH_AGENT_FDS_PER_PEER: u64 = 4;

/// Descriptors every process needs besides (libraries, its own services, stdio).
pub const BASE_FDS: u64 = 256;

/// Makes sure this process may open `need` file descriptors: raises its soft limit toward the
/// hard one if it must, or says in one line why it cannot.
pub fn open_files(need: u64) -> Result<(), String> {
    let Rlimit { current, maximum } = getrlimit(Resource::Nofile);
    // `None` is unlimited.
    if current.is_none_or(|c| c >= need) {
        return Ok(());
    }
    if maximum.is_some_and(|m| m < need) {
        return Err(format!(
            "this needs about {need} open files, but the hard limit (RLIMIT_NOFILE) is {}: raise it (ulimit -Hn, or LimitNOFILE= in a systemd unit) or run fewer robots",
            maximum.unwrap_or_default()
        ));
    }
    setrlimit(
        Resource::Nofile,
        Rlimit {
            current: Some(need),
            maximum,
        },
    )
    .map_err(|e| format!("cannot raise the open-files limit (RLIMIT_NOFILE) to {need}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_need_within_the_hard_limit_raises_the_soft_one() {
        let Rlimit { current, maximum } = getrlimit(Resource::Nofile);
        let need = current.unwrap_or(1024) + 1;
        if maximum.is_some_and(|m| m < need) {
            // A machine whose soft limit is already its hard one: the refusal names the limit.
            assert!(open_files(need).unwrap_err().contains("RLIMIT_NOFILE"));
            return;
        }
        open_files(need).unwrap();
        assert!(
            getrlimit(Resource::Nofile)
                .current
                .is_none_or(|c| c >= need)
        );
        let refused = open_files(u64::MAX).unwrap_err();
        assert!(refused.contains("RLIMIT_NOFILE"), "{refused}");
    }
}
