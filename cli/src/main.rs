//! The `waymaker` command-line tool.
use clap::Parser;

/// Motion-planner-augmented reinforcement learning.
#[derive(Parser)]
#[command(name = "waymaker", version, about)]
struct Cli {}

fn main() {
    let _ = Cli::parse();
}
