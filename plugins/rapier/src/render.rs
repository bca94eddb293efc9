//! Rendering of episodes to SVG or PNG (chosen by the file extension): the
//! table, the target region, obstacles, goal, object, the arm, the
//! end-effector trace (coloured by the route of the action that moved it:
//! direct step or planner path) and planner target configurations as ghost
//! arms (the paper's Fig. 4), as one picture or as a filmstrip of several
//! frames.
//!
//! ```no_run
//! use waymaker::Simulator;
//! use waymaker_rapier::{make_task, EpisodeRecorder};
//! let mut task = make_task("pusher-4obs").unwrap();
//! task.reset(0);
//! let mut rec = EpisodeRecorder::new(task.spec());
//! rec.record(&task);
//! for _ in 0..20 {
//!     let mut q = task.joint_positions();
//!     q[0] += 0.05;
//!     task.step(&q).unwrap();
//!     rec.record(&task);
//! }
//! rec.add_target(vec![0.3, -0.5, 0.4, 0.2]);
//! rec.render("episode.svg".as_ref()).unwrap();
//! rec.render_filmstrip("strip.png".as_ref(), 5).unwrap();
//! ```

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use waymaker::{EpisodeRenderer, Error, Result, Simulator};

use crate::geometry::Region;
use crate::task::{Objective, PlanarTask, TaskSpec};
use waymaker_robot::planar_tool::LastLinkPose;
use waymaker_robot::RectObstacle;
use waymaker_robot::{PlanarArm, PlanarTool};

/// The state drawn for one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeFrame {
    /// Joint positions.
    pub joint_positions: Vec<f64>,
    /// Object position (pushers).
    pub object: Option<[f64; 2]>,
    /// Goal position.
    pub goal: [f64; 2],
    /// End-effector position.
    pub end_effector: [f64; 2],
    /// Whether a planner action moved the arm into this state (a direct
    /// step otherwise); the trace is coloured by it.
    #[serde(default)]
    pub by_planner: bool,
}

impl EpisodeFrame {
    /// A frame from joint positions and a task observation (the layout of
    /// [`crate::task`]: goal after `3 dof` entries, then end effector, then
    /// object).
    pub fn from_observation(
        dof: usize,
        joint_positions: &[f64],
        observation: &[f64],
    ) -> Result<Self> {
        Error::check_dim("EpisodeFrame joint positions", dof, joint_positions.len())?;
        let base = 3 * dof;
        if observation.len() < base + 4 {
            return Err(Error::Dimension {
                context: "EpisodeFrame observation".into(),
                expected: base + 4,
                got: observation.len(),
            });
        }
        let object =
            (observation.len() >= base + 6).then(|| [observation[base + 4], observation[base + 5]]);
        Ok(Self {
            joint_positions: joint_positions.to_vec(),
            object,
            goal: [observation[base], observation[base + 1]],
            end_effector: [observation[base + 2], observation[base + 3]],
            by_planner: false,
        })
    }
}

/// Collects frames and planner targets of an episode and renders them.
#[derive(Clone, Debug)]
pub struct EpisodeRecorder {
    dof: usize,
    arm: PlanarArm,
    tool: PlanarTool,
    obstacles: Vec<RectObstacle>,
    target_region: Region,
    object_radius: Option<f64>,
    goal_radius: f64,
    /// Recorded frames, in order.
    pub frames: Vec<EpisodeFrame>,
    /// Planner target configurations (ghost arms).
    pub targets: Vec<Vec<f64>>,
    /// The frame at which each of `targets` was set (a panel shows only the
    /// targets set up to its frame); targets beyond its length show in
    /// every panel.
    target_frames: Vec<usize>,
    /// Picture size of one panel in pixels.
    pub panel_size: (u32, u32),
}

/// The renderer `waymaker render` uses for the rapier tasks: frames are
/// read from the task's observation layout ([`EpisodeFrame::from_observation`]),
/// pictures are SVG or PNG by the file extension.
impl EpisodeRenderer for EpisodeRecorder {
    fn add_frame(
        &mut self,
        joint_positions: &[f64],
        observation: &[f64],
        by_planner: bool,
    ) -> Result<()> {
        let frame = EpisodeFrame::from_observation(self.dof, joint_positions, observation)?;
        self.record_frame(EpisodeFrame {
            by_planner,
            ..frame
        });
        Ok(())
    }

    fn add_planner_target(&mut self, joint_positions: &[f64]) {
        self.add_target(joint_positions.to_vec());
    }

    fn draw_episode(&self, path: &Path) -> Result<()> {
        self.render(path)
    }

    fn draw_filmstrip(&self, path: &Path, panels: usize) -> Result<()> {
        self.render_filmstrip(path, panels)
    }
}

const VIEW: f64 = 0.46;

impl EpisodeRecorder {
    /// A recorder for the scene of `spec`.
    pub fn new(spec: &TaskSpec) -> Self {
        let object_radius = match spec.objective {
            Objective::Push { object_radius, .. } => Some(object_radius),
            Objective::Reach => None,
        };
        Self {
            dof: spec.arm.dof(),
            arm: spec.arm.clone(),
            tool: spec.tool.clone(),
            obstacles: spec.obstacles.clone(),
            target_region: spec.target_region,
            object_radius,
            goal_radius: spec.success_threshold,
            frames: Vec::new(),
            targets: Vec::new(),
            target_frames: Vec::new(),
            panel_size: (640, 640),
        }
    }

    /// Records the current state of a task.
    pub fn record(&mut self, task: &PlanarTask) {
        self.frames.push(EpisodeFrame {
            joint_positions: task.joint_positions(),
            object: task.object_position(),
            goal: task.goal(),
            end_effector: task.end_effector_xy(),
            by_planner: false,
        });
    }

    /// Records a frame.
    pub fn record_frame(&mut self, frame: EpisodeFrame) {
        self.frames.push(frame);
    }

    /// Adds a planner target configuration (drawn as a ghost arm), set at
    /// the last recorded frame.
    pub fn add_target(&mut self, q: Vec<f64>) {
        // `targets` is public: targets set without a frame show from the start.
        self.target_frames.resize(self.targets.len(), 0);
        self.target_frames.push(self.frames.len().saturating_sub(1));
        self.targets.push(q);
    }

    /// Renders the whole episode (last state, full trace, all targets) to
    /// `path` (`.svg` or `.png`).
    pub fn render(&self, path: &Path) -> Result<()> {
        let n = self.frames.len();
        if n == 0 {
            return Err(Error::InvalidInput("no frame recorded to render".into()));
        }
        self.draw_to(path, self.panel_size, &[n - 1])
    }

    /// Renders `panels` frames evenly spread over the episode side by side.
    pub fn render_filmstrip(&self, path: &Path, panels: usize) -> Result<()> {
        let n = self.frames.len();
        if n == 0 || panels == 0 {
            return Err(Error::InvalidInput(
                "a filmstrip needs at least one frame and one panel".into(),
            ));
        }
        let k = panels.min(n);
        let idx: Vec<usize> = (0..k)
            .map(|i| if k == 1 { n - 1 } else { i * (n - 1) / (k - 1) })
            .collect();
        let size = (self.panel_size.0 * k as u32, self.panel_size.1);
        self.draw_to(path, size, &idx)
    }

    fn draw_to(&self, path: &Path, size: (u32, u32), frames: &[usize]) -> Result<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let err = |e: String| Error::Simulation(format!("rendering {}: {e}", path.display()));
        match ext.as_deref() {
            Some("svg") => {
                let root = SVGBackend::new(path, size).into_drawing_area();
                self.draw_panels(&root, frames).map_err(err)?;
                root.present().map_err(|e| err(e.to_string()))
            }
            Some("png") => {
                let root = BitMapBackend::new(path, size).into_drawing_area();
                self.draw_panels(&root, frames).map_err(err)?;
                root.present().map_err(|e| err(e.to_string()))
            }
            _ => Err(Error::InvalidInput(format!(
                "{}: unknown picture format; expected a .svg or .png file",
                path.display()
            ))),
        }
    }

    fn draw_panels<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        frames: &[usize],
    ) -> std::result::Result<(), String> {
        root.fill(&RGBColor(250, 248, 242))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((1, frames.len()));
        for (area, &f) in panels.iter().zip(frames) {
            self.draw_panel(area, f).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        frame: usize,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (w, h) = area.dim_in_pixel();
        let side = w.min(h) as f64;
        let margin = 8;
        let chart = ChartBuilder::on(area)
            .margin(margin)
            .build_cartesian_2d(-VIEW..VIEW, -VIEW..VIEW)?;
        let plot = chart.plotting_area();
        let scale = |m: f64| (m / (2.0 * VIEW) * (side - 2.0 * margin as f64)).max(1.0);

        // Table and reach circle.
        plot.draw(&Rectangle::new(
            [(-VIEW, -VIEW), (VIEW, VIEW)],
            RGBColor(236, 231, 220).filled(),
        ))?;
        let reach: Vec<(f64, f64)> = (0..=96)
            .map(|k| {
                let a = k as f64 / 96.0 * std::f64::consts::TAU;
                let r = self.arm.reach();
                (
                    self.arm.base[0] + r * a.cos(),
                    self.arm.base[1] + r * a.sin(),
                )
            })
            .collect();
        plot.draw(&PathElement::new(
            reach,
            RGBColor(205, 198, 184).stroke_width(1),
        ))?;

        // Target region.
        let r = self.target_region;
        plot.draw(&Rectangle::new(
            [(r.min[0], r.min[1]), (r.max[0], r.max[1])],
            RGBColor(250, 214, 90).mix(0.55).filled(),
        ))?;

        // Obstacles.
        for o in &self.obstacles {
            let c: Vec<(f64, f64)> = o.corners().iter().map(|p| (p[0], p[1])).collect();
            plot.draw(&Polygon::new(c.clone(), RGBColor(84, 90, 102).filled()))?;
            let mut outline = c;
            outline.push(outline[0]);
            plot.draw(&PathElement::new(
                outline,
                RGBColor(48, 52, 60).stroke_width(2),
            ))?;
        }

        let current = &self.frames[frame];

        // Goal.
        let g = current.goal;
        plot.draw(&Circle::new(
            (g[0], g[1]),
            scale(self.goal_radius) as i32,
            RGBColor(20, 20, 20).mix(0.12).filled(),
        ))?;
        plot.draw(&Circle::new(
            (g[0], g[1]),
            scale(self.goal_radius) as i32,
            RGBColor(20, 20, 20).stroke_width(2),
        ))?;

        // Ghost arms of the planner targets set so far.
        for (i, t) in self.targets.iter().enumerate() {
            let set_at = self.target_frames.get(i).copied().unwrap_or(0);
            if t.len() == self.arm.dof() && set_at <= frame {
                self.draw_arm(plot, t, RGBColor(150, 90, 40).mix(0.35), scale)?;
            }
        }

        // End-effector trace up to this frame, one piece per run of frames
        // reached by the same route.
        let mut start = 0;
        while start < frame {
            let by_planner = self.frames[start + 1].by_planner;
            let mut end = start + 1;
            while end < frame && self.frames[end + 1].by_planner == by_planner {
                end += 1;
            }
            let piece: Vec<(f64, f64)> = self.frames[start..=end]
                .iter()
                .map(|f| (f.end_effector[0], f.end_effector[1]))
                .collect();
            plot.draw(&PathElement::new(
                piece,
                route_colour(by_planner).mix(0.85).stroke_width(3),
            ))?;
            start = end;
        }

        // Object.
        if let (Some(o), Some(radius)) = (current.object, self.object_radius) {
            plot.draw(&Circle::new(
                (o[0], o[1]),
                scale(radius) as i32,
                RGBColor(60, 170, 90).filled(),
            ))?;
            plot.draw(&Circle::new(
                (o[0], o[1]),
                scale(radius) as i32,
                RGBColor(30, 110, 55).stroke_width(2),
            ))?;
        }

        // The arm.
        self.draw_arm(
            plot,
            &current.joint_positions,
            RGBColor(52, 101, 164).to_rgba(),
            scale,
        )?;
        let ee = current.end_effector;
        plot.draw(&Circle::new(
            (ee[0], ee[1]),
            (scale(self.arm.link_radius) * 0.9) as i32 + 1,
            RGBColor(220, 70, 60).filled(),
        ))?;

        // Which frame, and the key of the trace's colours.
        let font = ("sans-serif", 18).into_font();
        let route = if frame == 0 {
            "start"
        } else if current.by_planner {
            "planner path"
        } else {
            "direct step"
        };
        area.draw_text(
            &format!("frame {frame}: {route}"),
            &font.color(&RGBColor(30, 30, 30)),
            (14, 12),
        )?;
        for (k, (label, by_planner)) in [("direct steps", false), ("planner paths", true)]
            .iter()
            .enumerate()
        {
            let y = h as i32 - 40 + 20 * k as i32;
            area.draw(&PathElement::new(
                vec![(14, y), (40, y)],
                route_colour(*by_planner).stroke_width(3),
            ))?;
            area.draw_text(label, &font.color(&RGBColor(30, 30, 30)), (46, y - 9))?;
        }
        Ok(())
    }

    fn draw_arm<DB: DrawingBackend>(
        &self,
        plot: &DrawingArea<
            DB,
            plotters::coord::cartesian::Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
        q: &[f64],
        color: RGBAColor,
        scale: impl Fn(f64) -> f64,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let pts = self.arm.joint_points(q);
        let width = (2.0 * scale(self.arm.link_radius)) as u32;
        let path: Vec<(f64, f64)> = pts.iter().map(|p| (p[0], p[1])).collect();
        plot.draw(&PathElement::new(path, color.stroke_width(width.max(2))))?;
        for p in &pts {
            plot.draw(&Circle::new(
                (p[0], p[1]),
                scale(self.arm.link_radius) as i32,
                color.filled(),
            ))?;
        }
        for (a, b, r) in self.tool.capsules_at(&LastLinkPose::of(&self.arm, q)) {
            let width = (2.0 * scale(r)) as u32;
            plot.draw(&PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                color.stroke_width(width.max(2)),
            ))?;
            for p in [a, b] {
                plot.draw(&Circle::new((p[0], p[1]), scale(r) as i32, color.filled()))?;
            }
        }
        plot.draw(&Circle::new(
            (pts[0][0], pts[0][1]),
            (scale(self.arm.link_radius) * 1.6) as i32,
            RGBColor(30, 30, 30).filled(),
        ))?;
        Ok(())
    }
}

/// The colour of the end-effector trace reached by each route.
fn route_colour(by_planner: bool) -> RGBColor {
    if by_planner {
        RGBColor(120, 60, 170)
    } else {
        RGBColor(220, 70, 60)
    }
}

/// Renders recorded `frames` (and planner `targets` as ghost arms) of a task
/// to `path` (`.svg` or `.png`).
pub fn render_episode(
    spec: &TaskSpec,
    frames: &[EpisodeFrame],
    targets: &[Vec<f64>],
    path: &Path,
) -> Result<()> {
    let mut rec = EpisodeRecorder::new(spec);
    rec.frames = frames.to_vec();
    rec.targets = targets.to_vec();
    rec.render(path)
}
