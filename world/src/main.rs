//! `swarm-world`: see the crate docs of `swarm_world`.

fn main() -> std::process::ExitCode {
    swarm_world::main_entry()
}
