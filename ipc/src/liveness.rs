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

/// What the kernel says a process is doing, for telling a hung process from a busy one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Activity {
    /// The state letter of `/proc/<pid>/stat`: `R` running or runnable, `S`/`D` sleeping,
    /// `T`/`t` stopped or traced, `Z`/`X` gone.
    pub state: char,
    /// CPU time the process has run, nanoseconds (`/proc/<pid>/schedstat`; with no schedstat,
    /// `utime + stime` from `stat` in clock ticks of 10 ms).
    pub cpu_ns: u64,
}

impl Activity {
    /// Whether the process is stopped (SIGSTOP) or stopped under a tracer.
    pub fn stopped(self) -> bool {
        matches!(self.state, 'T' | 't')
    }

    /// Whether the process is working, however slowly: it waits for the CPU or has it (`R`),
    /// or waits in the kernel for something it asked for (`D`: a page, a disk, a lock of the
    /// kernel's), which a busy machine makes long. Only a sleep it chose (`S`) is idle.
    pub fn working(self) -> bool {
        matches!(self.state, 'R' | 'D' | 'W')
    }
}

/// Parses the state and the CPU time from `/proc/<pid>/stat` text.
fn parse_stat(stat: &str) -> Option<(char, u64)> {
    let (_, rest) = stat.rsplit_once(')')?;
    let mut fields = rest.split_whitespace();
    let state = fields.next()?.chars().next()?;
    // After the state: ppid pgrp session tty_nr tpgid flags minflt cminflt majflt cmajflt utime
    // stime — utime is the 11th field after the state.
    let utime: u64 = fields.nth(10)?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some((state, (utime + stime) * 10_000_000))
}

/// What process `pid` is doing, if it exists.
pub fn activity(pid: u32) -> Option<Activity> {
    if pid == 0 {
        return None;
    }
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let (state, stat_cpu_ns) = parse_stat(&stat)?;
    let cpu_ns = std::fs::read_to_string(format!("/proc/{pid}/schedstat"))
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(stat_cpu_ns);
    Some(Activity { state, cpu_ns })
}

#[cfg(test)]
mod activity_tests {
    use super::*;

    #[test]
    fn the_state_and_cpu_time_are_read_after_the_command_name() {
        let stat = "42 (a (b) c) S 1 42 42 0 -1 4194560 100 0 0 0 7 3 0 0 20 0 1 0";
        assert_eq!(parse_stat(stat), Some(('S', 100_000_000)));
        assert_eq!(parse_stat("42 (x) T"), None);
    }

    #[test]
    fn a_sleeping_process_is_not_stopped_until_sigstop() {
        let mut child = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        let pid = child.id();
        let sleeping = activity(pid).unwrap();
        assert!(!sleeping.stopped(), "{sleeping:?}");
        assert!(
            !Activity {
                state: 'S',
                cpu_ns: 0
            }
            .working()
                && Activity {
                    state: 'D',
                    cpu_ns: 0
                }
                .working()
        );
        let stop = |sig: &str| {
            std::process::Command::new("kill")
                .args([sig, &pid.to_string()])
                .status()
                .unwrap()
        };
        stop("-STOP");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
        while !activity(pid).unwrap().stopped() && std::time::Instant::now() < deadline {
            std::thread::yield_now();
        }
        assert!(activity(pid).unwrap().stopped());
        let _ = child.kill();
        let _ = child.wait();
        assert_eq!(activity(pid), None);
        assert_eq!(activity(0), None);
        assert!(activity(std::process::id()).unwrap().cpu_ns > 0);
    }
}
