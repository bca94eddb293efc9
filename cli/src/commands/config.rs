//! `waymaker config list | show NAME`.

use anyhow::Result;

use crate::presets::load;
use waymaker_experiment::presets::{preset_text, PRESETS};

/// Preset configs.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// List the preset configs.
    List,
    /// Print a preset config (TOML).
    Show {
        /// Preset name, e.g. `pusher-4obs-mp-sac`.
        name: String,
    },
    /// Parse configs and build their environment and agent, without training.
    Check {
        /// Config files or preset names (default: every preset).
        configs: Vec<String>,
    },
}

/// Runs the subcommand.
pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::List => {
            let width = PRESETS.iter().map(|(n, _)| n.len()).max().unwrap_or(0) + 2;
            for (name, _) in PRESETS {
                let config = load(name)?;
                println!(
                    "{name:<width$} task={:<14} router={:<16} agent={}",
                    config.environment.task.typetag_name(),
                    config.environment.action_space.router.typetag_name(),
                    config.agent.typetag_name()
                );
            }
            Ok(())
        }
        Command::Show { name } => match preset_text(&name) {
            Some(text) => {
                print!("{text}");
                Ok(())
            }
            None => load(&name).map(|_| ()),
        },
        Command::Check { configs } => {
            let names: Vec<String> = if configs.is_empty() {
                PRESETS.iter().map(|(n, _)| n.to_string()).collect()
            } else {
                configs
            };
            for spec in names {
                let config = load(&spec)?;
                let env = config.build_env()?;
                let agent = config.build_agent(&env, 0)?;
                println!(
                    "ok {spec}: task {} (observation {}, action {}), agent {}",
                    env.simulator().name(),
                    env.observation_dim(),
                    env.action_dim(),
                    agent.name()
                );
            }
            Ok(())
        }
    }
}
