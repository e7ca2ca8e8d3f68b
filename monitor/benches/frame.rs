//! Frame time of the monitor with 4, 64 and 256 robots (and full trails), drawn into an
//! off-screen 200×60 terminal: the budget is 50 ms a frame.
//!
//! `cargo bench -p swarm-monitor --bench frame` (or `scripts/bench.sh monitor`).

use std::time::Instant;

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use swarm_monitor::testing::synthetic;
use swarm_monitor::ui::draw;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let frames = if quick { 3 } else { 50 };
    println!("monitor frame time, 200x60 terminal, {frames} frames (budget 50 ms)");
    println!(
        "{:>7} {:>10} {:>10} {:>12}",
        "robots", "mean ms", "max ms", "of budget"
    );
    for robots in [4usize, 64, 256, 1024] {
        let mut app = synthetic(robots);
        let mut terminal = Terminal::new(TestBackend::new(200, 60)).expect("test backend");
        let mut worst = 0.0f64;
        let start = Instant::now();
        for _ in 0..frames {
            let t = Instant::now();
            app.push_frame();
            terminal.draw(|f| draw(f, &app)).expect("draw");
            worst = worst.max(t.elapsed().as_secs_f64());
        }
        let mean = start.elapsed().as_secs_f64() / f64::from(frames);
        println!(
            "{robots:>7} {:>10.2} {:>10.2} {:>11.0}%",
            mean * 1e3,
            worst * 1e3,
            mean / 0.05 * 100.0
        );
    }
}
