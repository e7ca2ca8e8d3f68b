//! Reading a process's state from the text of Linux's `/proc/<pid>/stat` (the caller reads the
//! file; this only parses it), so every binary judges "alive" the same way.

/// Whether a `/proc/<pid>/stat` line describes a live process: not a zombie (`Z`) and not dead
/// (`X`). The state follows the parenthesised command name, which may itself contain spaces and
/// parentheses, so it is found after the *last* `)`.
pub fn alive(stat: &str) -> bool {
    stat.rsplit_once(')').is_some_and(|(_, rest)| {
        !matches!(rest.trim_start().chars().next(), Some('Z' | 'X') | None)
    })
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
}
