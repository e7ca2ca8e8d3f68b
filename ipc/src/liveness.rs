//! Whether a process lives, judged one way by every binary: from the text of Linux's
//! `/proc/<pid>/stat`. Reading it costs a few microseconds, far less than listing iceoryx2
//! nodes, so it is what the world and the agents poll.

/// Whether a `/proc/<pid>/stat` line describes a live process: not a zombie (`Z`) and not dead
/// (`X`). The state follows the parenthesised command name, which may itself contain spaces and
/// parentheses, so it is found after the *last* `)`.
pub fn alive(stat: &str) -> bool {
    stat.rsplit_once(')').is_some_and(|(_, rest)| {
        !matches!(rest.trim_start().chars().next(), Some('Z' | 'X') | None)
    })
}

/// Whether process `pid` is alive (0 never is).
pub fn process_alive(pid: u32) -> bool {
    pid != 0 && std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| alive(&s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zombies_and_the_dead_are_not_alive() {
        assert!(alive("123 (swarm-agent) S 1 2 3"));
        assert!(alive("123 (a (b) c) R 1"));
        assert!(!alive("123 (swarm-agent) Z 1"));
        assert!(!alive("123 (x) X 1"));
        assert!(!alive(""));
    }

    #[test]
    fn this_process_lives_and_pid_zero_does_not() {
        assert!(process_alive(std::process::id()));
        assert!(!process_alive(0));
    }
}
