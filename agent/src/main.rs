//! `swarm-agent`: see the crate docs of `swarm_agent`.

fn main() -> std::process::ExitCode {
    swarm_agent::main_entry()
}
