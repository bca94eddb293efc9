//! The `waymaker` command-line tool: one binary that links every plugin and
//! runs experiments, planners and benchmarks.

mod commands;
mod plots;
mod presets;
mod progress;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Motion-planner-augmented reinforcement learning.
#[derive(Parser, Debug)]
#[command(name = "waymaker", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Train an agent (default: planner-augmented SAC on Pusher-4obs).
    Train(commands::train::Args),
    /// Evaluate a run's policy (stochastic and deterministic).
    Eval(commands::eval::Args),
    /// Summarize a run: planner use by outcome, H, updates, throughput.
    Inspect(commands::inspect::Args),
    /// Train several configs over several seeds and plot them together.
    Compare(commands::compare::Args),
    /// Render a filmstrip of one episode of a run.
    Render(commands::render::Args),
    /// Plot the end-effector positions runs visited early in training.
    Explore(commands::explore::Args),
    /// Write a run's policy into a small directory that eval and render accept.
    ExportPolicy(commands::export_policy::Args),
    /// List, show and check the preset configs.
    #[command(subcommand)]
    Config(commands::config::Command),
    /// Solve a scene file's queries and write the paths (bench path-file format).
    Plan(commands::plan::Args),
    /// Export a task's static planning scene (bench scene format).
    Scene(commands::scene::Args),
    /// Benchmarks that print JSON.
    #[command(subcommand)]
    Bench(commands::bench::Command),
}

/// Restores the default action of SIGPIPE, which Rust programs ignore: a
/// reader that closes the pipe early (`waymaker inspect RUN | head`) then
/// ends this process quietly, as it ends any Unix tool, instead of making
/// the next print panic.
#[cfg(unix)]
fn quiet_on_closed_pipe() {
    // SAFETY: called once at start-up, before any thread is spawned.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    quiet_on_closed_pipe();
    waymaker_plugins::link();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Train(a) => commands::train::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Inspect(a) => commands::inspect::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Render(a) => commands::render::run(a),
        Command::Explore(a) => commands::explore::run(a),
        Command::ExportPolicy(a) => commands::export_policy::run(a),
        Command::Config(c) => commands::config::run(c),
        Command::Bench(c) => commands::bench::run(c),
        Command::Plan(a) => commands::plan::run(a),
        Command::Scene(a) => commands::scene::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(exit_code(&e))
        }
    }
}

/// The error and its causes on one line.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ").replace('\n', " ")
}

/// 2 for bad input (config, files, arguments), 1 for anything else.
fn exit_code(e: &anyhow::Error) -> u8 {
    use waymaker::Error as E;
    match e.downcast_ref::<E>() {
        Some(
            E::Config { .. }
            | E::Io { .. }
            | E::Model { .. }
            | E::InvalidInput(_)
            | E::Checkpoint { .. }
            | E::Dimension { .. },
        ) => 2,
        _ if e.downcast_ref::<commands::UsageError>().is_some() => 2,
        _ => 1,
    }
}
