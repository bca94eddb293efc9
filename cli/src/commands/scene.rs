//! `waymaker scene export --task NAME [--output FILE]`: a task's static
//! planning scene in the shared scene format.

use std::path::PathBuf;

/// Planning-scene commands.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: SceneCommand,
}

/// Scene subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum SceneCommand {
    /// Write the static scene (arm and obstacles, no object) of a task as JSON.
    Export {
        /// Task name: reacher-4obs, pusher-2obs or pusher-4obs.
        #[arg(long)]
        task: String,
        /// Output file (default: print to stdout).
        #[arg(long)]
        output: Option<PathBuf>,
    },
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        SceneCommand::Export { task, output } => {
            let scene = waymaker_rapier::planning_scene(&task)?;
            match output {
                Some(path) => {
                    scene.to_json_file(&path)?;
                    println!(
                        "{}",
                        serde_json::json!({"task": task, "output": path.display().to_string(),
                            "obstacles": scene.obstacles.len()})
                    );
                }
                None => println!("{}", serde_json::to_string_pretty(&scene)?),
            }
            Ok(())
        }
    }
}
