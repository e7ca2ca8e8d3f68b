//! `swarm-monitor`: see the crate docs of `swarm_monitor`.

fn main() -> std::process::ExitCode {
    swarm_monitor::main_entry()
}
