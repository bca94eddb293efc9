//! Pictures of one episode, for tasks that can draw themselves: the
//! renderer a [`Simulator`](crate::Simulator) offers through
//! [`Simulator::episode_renderer`](crate::Simulator::episode_renderer) is
//! fed the state after every executed env step and the planner's targets,
//! then draws the whole episode or a filmstrip of it (the paper's Fig. 4).
//! How it draws (which library, which file formats) is the task's own
//! business; `waymaker render` only feeds it.

use std::path::Path;

use crate::Result;

/// Collects the states of one episode and draws them.
pub trait EpisodeRenderer {
    /// Records the state after one env step: the joint positions and the
    /// observation, and whether a planner action moved the robot there (a
    /// direct step otherwise).
    fn add_frame(
        &mut self,
        joint_positions: &[f64],
        observation: &[f64],
        by_planner: bool,
    ) -> Result<()>;
    /// Marks a planner action's target configuration, set at the last
    /// recorded frame.
    fn add_planner_target(&mut self, joint_positions: &[f64]);
    /// Draws the whole episode in one picture into `path` (the renderer
    /// chooses the format by the extension and says which it supports).
    fn draw_episode(&self, path: &Path) -> Result<()>;
    /// Draws `panels` frames spread evenly over the episode, side by side,
    /// into `path`.
    fn draw_filmstrip(&self, path: &Path, panels: usize) -> Result<()>;
}
