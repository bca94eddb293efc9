//! The rapier2d world of a planar arm on a top-down table: a multibody arm
//! under joint-position control, static obstacles and an optional sliding
//! object.
//!
//! One control step ([`ArmWorld::control_step`]) runs
//! [`PhysicsSettings::substeps`] rapier pipeline steps. Before each pipeline
//! step the joint motors get a reference that moves from the measured joint
//! positions toward the commanded target at most `velocity_limit · h` per
//! substep of length `h`. The motors are rapier's implicit
//! (acceleration-based) spring-dampers with a bounded torque, so the arm
//! tracks the target stiffly and never moves faster than the rate limit asks.
//!
//! Contacts with obstacles are speculative: the world's prediction distance
//! ([`PhysicsSettings::contact_prediction_distance`]) covers the farthest any
//! point of the arm moves in one pipeline step, so contacts exist before a
//! link reaches an obstacle and the arm stops against it instead of passing
//! through. rapier's CCD is off (it clamps link poses without updating the
//! multibody's joint coordinates), and so is per-body soft CCD (it drops the
//! speculative contacts of a rotating link's far end). Joint limits are hard:
//! a joint pushed past its limit is projected back after every pipeline
//! step.

use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::MAX_JOINTS;
use waymaker::error::require_positive;
use waymaker::{Error, Result};
use waymaker_robot::RectObstacle;
use waymaker_robot::{PlanarArm, PlanarTool};

/// Standard gravity (m/s²), the load of the object on the table.
const GRAVITY: f64 = 9.81;

/// Physics settings of a task; the defaults are the tuned ones that the
/// stability tests and the speed benchmark use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Simulated seconds per control (env) step.
    pub control_period_s: f64,
    /// rapier pipeline steps per control step (collision detection and a
    /// solve each).
    pub substeps: usize,
    /// rapier solver iterations per pipeline step (`num_solver_iterations`,
    /// the small steps of its TGS-soft solver).
    pub solver_iterations: usize,
    /// Gauss-Seidel sweeps per solver substep (`num_internal_pgs_iterations`):
    /// more sweeps converge the coupled joint motors of the arm.
    pub pgs_iterations: usize,
    /// Motor stiffness (1/s², acceleration-based: mass-independent).
    pub motor_stiffness: f64,
    /// Motor damping (1/s).
    pub motor_damping: f64,
    /// Largest motor torque (N·m); bounds the push against an obstacle.
    pub motor_max_torque: f64,
    /// Largest joint speed the position reference moves at (rad/s). The
    /// motion limits handed to the planner are below this, so planned
    /// motions are tracked without lag.
    pub reference_velocity_limit: f64,
    /// Density of the arm links (kg/m², 2-D).
    pub link_density: f64,
    /// Density of the object (kg/m², 2-D).
    pub object_density: f64,
    /// Linear damping of the object: its sliding friction with the table
    /// (1/s).
    pub object_linear_damping: f64,
    /// Angular damping of the object (1/s).
    pub object_angular_damping: f64,
    /// Coulomb friction coefficient between the object and the table it
    /// slides on (the plane of the 2-D world, under gravity 9.81 m/s²): a
    /// sliding object decelerates by `μ g` whatever its speed, so that it
    /// stops soon after the arm stops pushing, as a puck on a table does.
    /// The viscous `object_linear_damping` alone slows it in proportion to
    /// its speed, so a push of 0.04 m at the arm's speed slides it 0.29 m.
    /// Its spin slows as a uniformly loaded disc's, by `4 μ g / (3 r)`.
    /// 0 turns the table off; it is the default, so that every config and
    /// run directory written before this field keeps its physics.
    pub object_table_friction: f64,
    /// Friction coefficient of the arm and object colliders.
    pub friction: f64,
    /// Speculative-contact distance of the world (m, rapier's prediction
    /// distance): colliders closer than this get contact constraints before
    /// they touch, so a link cannot cross this gap within one pipeline step.
    /// It must exceed the farthest any point of the arm moves per pipeline
    /// step: the default 0.12 m is the worst case of the default arm (all four
    /// joints at the 3 rad/s rate limit, 1.0 m of summed lever arms, 0.04 s).
    pub contact_prediction_distance: f64,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            control_period_s: 0.04,
            substeps: 2,
            solver_iterations: 4,
            pgs_iterations: 1,
            motor_stiffness: 100_000.0,
            motor_damping: 600.0,
            motor_max_torque: 1.0,
            reference_velocity_limit: 3.0,
            link_density: 10.0,
            object_density: 10.0,
            object_linear_damping: 5.0,
            object_angular_damping: 5.0,
            object_table_friction: 0.0,
            friction: 0.5,
            contact_prediction_distance: 0.12,
        }
    }
}

impl PhysicsSettings {
    /// Checks value ranges; errors name the field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let positive = [
            ("control_period_s", self.control_period_s),
            ("motor_stiffness", self.motor_stiffness),
            ("motor_damping", self.motor_damping),
            ("motor_max_torque", self.motor_max_torque),
            ("reference_velocity_limit", self.reference_velocity_limit),
            ("link_density", self.link_density),
            ("object_density", self.object_density),
        ];
        for (name, v) in positive {
            require_positive(file, format!("physics.{name}"), v)?;
        }
        let non_negative = [
            ("object_linear_damping", self.object_linear_damping),
            ("object_angular_damping", self.object_angular_damping),
            ("object_table_friction", self.object_table_friction),
            ("friction", self.friction),
            (
                "contact_prediction_distance",
                self.contact_prediction_distance,
            ),
        ];
        for (name, v) in non_negative {
            waymaker::error::require_non_negative(file, format!("physics.{name}"), v)?;
        }
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(Error::config(
                file,
                "physics.substeps",
                format!("is {}; expected 1..=1000", self.substeps),
            ));
        }
        if self.solver_iterations == 0 || self.solver_iterations > 100 {
            return Err(Error::config(
                file,
                "physics.solver_iterations",
                format!("is {}; expected 1..=100", self.solver_iterations),
            ));
        }
        Ok(())
    }

    /// Simulated seconds of one pipeline step.
    pub fn substep_s(&self) -> f64 {
        self.control_period_s / self.substeps as f64
    }
}

/// A round object that slides on the table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSpec {
    /// Radius of the disc (m).
    pub radius: f64,
}

/// A rapier2d world: arm, obstacles and optional object, with its pipeline
/// kept between steps (no allocation per step once warm).
pub struct ArmWorld {
    world: PhysicsWorld,
    settings: PhysicsSettings,
    links: Vec<RigidBodyHandle>,
    first_link_joint: MultibodyJointHandle,
    object: Option<(RigidBodyHandle, ObjectSpec)>,
    dof: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    substeps_run: u64,
}

impl ArmWorld {
    /// Builds the world with the arm (and the tool on its last link) at
    /// joint positions `q`, the object (if any) at `object_xy`.
    pub fn new(
        arm: &PlanarArm,
        tool: &PlanarTool,
        obstacles: &[RectObstacle],
        object: Option<(ObjectSpec, [f64; 2])>,
        settings: &PhysicsSettings,
        q: &[f64],
    ) -> Result<Self> {
        let dof = arm.dof();
        Error::check_dim("ArmWorld::new joint positions", dof, q.len())?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        let p = &mut world.integration_parameters;
        p.dt = settings.substep_s() as f32;
        p.num_solver_iterations = settings.solver_iterations;
        p.num_internal_pgs_iterations = settings.pgs_iterations.max(1);
        p.length_unit = 0.1;
        // Contacts are kept by speculative contacts alone, with a
        // world-wide prediction distance that covers the sweep of every point
        // of every link over one pipeline step. Two rapier features are off on
        // purpose:
        // - CCD clamps the poses of fast rigid bodies without touching the
        //   multibody's joint coordinates; the clamped link poses then
        //   disagree with the coordinates the next step restarts from.
        // - Per-body "soft CCD" culls a pair whose tight AABBs do not overlap
        //   unless the body *origin* (the link's joint) moves toward it, which
        //   drops the speculative contacts of a rotating link's far end.
        p.max_ccd_substeps = 0;
        p.normalized_prediction_distance =
            settings.contact_prediction_distance as f32 / p.length_unit;

        for ob in obstacles {
            let body = RigidBodyBuilder::fixed()
                .translation(Vector::new(ob.center[0] as f32, ob.center[1] as f32))
                .rotation(ob.angle as f32);
            let collider =
                ColliderBuilder::cuboid(ob.half_extents[0] as f32, ob.half_extents[1] as f32)
                    .friction(settings.friction as f32);
            world.insert(body, collider);
        }

        let base = world.insert_body(
            RigidBodyBuilder::fixed()
                .translation(Vector::new(arm.base[0] as f32, arm.base[1] as f32)),
        );
        let r = arm.link_radius as f32;
        let mut links = Vec::with_capacity(dof);
        let mut first_link_joint = None;
        let mut parent = base;
        let mut parent_length = 0.0f32;
        for (i, &len) in arm.link_lengths.iter().enumerate() {
            let len = len as f32;
            let body = RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .translation(Vector::new(arm.base[0] as f32, arm.base[1] as f32));
            let collider =
                ColliderBuilder::capsule_from_endpoints(Vector::ZERO, Vector::new(len, 0.0), r)
                    .density(settings.link_density as f32)
                    .friction(settings.friction as f32);
            let (handle, _) = world.insert(body, collider);
            if i + 1 == dof {
                // The tool is part of the last link's body: the link frame
                // is the tool's frame.
                for c in &tool.capsules {
                    let point = |p: [f64; 2]| Vector::new(p[0] as f32, p[1] as f32);
                    let collider = ColliderBuilder::capsule_from_endpoints(
                        point(c.a),
                        point(c.b),
                        c.radius as f32,
                    )
                    .density(settings.link_density as f32)
                    .friction(settings.friction as f32);
                    world.insert_collider(collider, Some(handle));
                }
            }
            let [lo, hi] = arm.joint_limits[i];
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(parent_length, 0.0))
                .local_anchor2(Vector::ZERO)
                .limits([lo as f32, hi as f32])
                .motor_position(
                    q[i] as f32,
                    settings.motor_stiffness as f32,
                    settings.motor_damping as f32,
                )
                .motor_max_force(settings.motor_max_torque as f32)
                .contacts_enabled(false);
            let jh = world
                .insert_multibody_joint(parent, handle, joint)
                .ok_or_else(|| Error::Simulation("could not build the arm multibody".into()))?;
            if i == 0 {
                first_link_joint = Some(jh);
            }
            links.push(handle);
            parent = handle;
            parent_length = len;
        }
        let first_link_joint =
            first_link_joint.ok_or_else(|| Error::Simulation("the arm has no joint".into()))?;

        let object = object.map(|(spec, xy)| {
            let body = RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .linear_damping(settings.object_linear_damping as f32)
                .angular_damping(settings.object_angular_damping as f32)
                .translation(Vector::new(xy[0] as f32, xy[1] as f32));
            let collider = ColliderBuilder::ball(spec.radius as f32)
                .density(settings.object_density as f32)
                .friction(settings.friction as f32);
            (world.insert(body, collider).0, spec)
        });

        let (lower, upper) = arm.joint_limits.iter().map(|b| (b[0], b[1])).unzip();
        let mut out = Self {
            world,
            settings: settings.clone(),
            links,
            first_link_joint,
            object,
            dof,
            lower,
            upper,
            substeps_run: 0,
        };
        out.set_joint_positions(q);
        Ok(out)
    }

    /// Places the arm at `q` at rest (coordinates, link poses and motor
    /// targets).
    fn set_joint_positions(&mut self, q: &[f64]) {
        let settings = &self.settings;
        let mb_joints = &mut self.world.multibody_joints;
        let (mb, _) = mb_joints
            .get_mut(self.first_link_joint)
            .expect("the arm multibody exists");
        let mut disp = [0.0f32; MAX_JOINTS];
        for link in mb.links().skip(1) {
            let i = link.link_id() - 1;
            let current = link.joint().coords()[DIM];
            disp[link.assembly_id()] = q[i] as f32 - current;
        }
        mb.apply_displacements(&disp[..mb.ndofs()]);
        mb.generalized_velocity_mut().fill(0.0);
        for id in 1..mb.num_links() {
            let link = mb.link_mut(id).expect("link exists");
            link.joint.data.set_motor(
                JointAxis::AngX,
                q[id - 1] as f32,
                0.0,
                settings.motor_stiffness as f32,
                settings.motor_damping as f32,
            );
        }
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// The underlying rapier world (bodies, colliders, narrow phase), for
    /// inspection.
    pub fn physics_world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Rigid-body handles of the arm links, base to tip.
    pub fn link_bodies(&self) -> &[RigidBodyHandle] {
        &self.links
    }

    /// Number of arm joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The physics settings.
    pub fn settings(&self) -> &PhysicsSettings {
        &self.settings
    }

    /// Pipeline steps run since construction.
    pub fn substeps_run(&self) -> u64 {
        self.substeps_run
    }

    /// Writes the joint positions into `out`.
    pub fn joint_positions_into(&self, out: &mut [f64]) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.first_link_joint)
            .expect("the arm multibody exists");
        for link in mb.links().skip(1) {
            out[link.link_id() - 1] = link.joint().coords()[DIM] as f64;
        }
    }

    /// Writes the joint velocities into `out`.
    pub fn joint_velocities_into(&self, out: &mut [f64]) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.first_link_joint)
            .expect("the arm multibody exists");
        let v = mb.generalized_velocity();
        for link in mb.links().skip(1) {
            out[link.link_id() - 1] = v[link.assembly_id()] as f64;
        }
    }

    /// Object position, when there is an object.
    pub fn object_position(&self) -> Option<[f64; 2]> {
        self.object.map(|(h, _)| {
            let t = self.world.bodies[h].translation();
            [t.x as f64, t.y as f64]
        })
    }

    /// Object linear velocity, when there is an object.
    pub fn object_velocity(&self) -> Option<[f64; 2]> {
        self.object.map(|(h, _)| {
            let v = self.world.bodies[h].linvel();
            [v.x as f64, v.y as f64]
        })
    }

    /// World pose (x, y, angle) of each link's frame (at its joint).
    pub fn link_frames(&self) -> Vec<[f64; 3]> {
        self.links
            .iter()
            .map(|&h| {
                let b = &self.world.bodies[h];
                let t = b.translation();
                [t.x as f64, t.y as f64, b.rotation().angle() as f64]
            })
            .collect()
    }

    /// Runs one control step toward the joint-position `target` (clamped
    /// into the joint limits). The reference moves linearly from the measured
    /// positions to the target over the control period, at most
    /// `reference_velocity_limit` fast; the stiff implicit motor reaches each
    /// substep's reference by the end of that substep (a velocity
    /// feed-forward would count the motion twice).
    pub fn control_step(&mut self, target: &[f64]) {
        let n = self.settings.substeps;
        let period = self.settings.control_period_s;
        let max_delta = self.settings.reference_velocity_limit * period;
        let stiffness = self.settings.motor_stiffness as f32;
        let damping = self.settings.motor_damping as f32;
        let mut start = [0.0f64; 16];
        let mut delta = [0.0f64; 16];
        self.joint_positions_into(&mut start[..self.dof]);
        for i in 0..self.dof {
            let goal = target[i].clamp(self.lower[i], self.upper[i]);
            delta[i] = (goal - start[i]).clamp(-max_delta, max_delta);
        }
        for k in 1..=n {
            let frac = k as f64 / n as f64;
            {
                let (mb, _) = self
                    .world
                    .multibody_joints
                    .get_mut(self.first_link_joint)
                    .expect("the arm multibody exists");
                for id in 1..mb.num_links() {
                    let i = id - 1;
                    let link = mb.link_mut(id).expect("link exists");
                    link.joint.data.set_motor(
                        JointAxis::AngX,
                        (start[i] + frac * delta[i]) as f32,
                        0.0,
                        stiffness,
                        damping,
                    );
                }
            }
            self.apply_table_friction();
            self.world.step();
            self.enforce_joint_limits();
            self.substeps_run += 1;
        }
    }

    /// One pipeline step of the table's Coulomb friction on the object
    /// ([`PhysicsSettings::object_table_friction`]): its speed and spin fall
    /// by the step's deceleration, to rest and not past it.
    fn apply_table_friction(&mut self) {
        let mu = self.settings.object_table_friction;
        let Some((handle, spec)) = self.object else {
            return;
        };
        if mu == 0.0 {
            return;
        }
        let dv = (mu * GRAVITY * self.settings.substep_s()) as f32;
        let dw = (4.0 * mu * GRAVITY * self.settings.substep_s() / (3.0 * spec.radius)) as f32;
        let body = &mut self.world.bodies[handle];
        let v = body.linvel();
        let speed = v.length();
        let slowed = if speed > dv {
            v * (1.0 - dv / speed)
        } else {
            Vector::ZERO
        };
        body.set_linvel(slowed, true);
        let w = body.angvel();
        body.set_angvel(w.signum() * (w.abs() - dw).max(0.0), true);
    }

    /// Makes the joint limits hard. rapier's multibody limit constraints only
    /// engage once a joint is already past its limit (they are not
    /// speculative), so a joint driven by contacts or by the coupling of the
    /// other joints ends a step past its limit by up to its speed times the
    /// step. Such a joint is projected back onto the limit and its velocity
    /// past the limit removed; the link poses follow.
    fn enforce_joint_limits(&mut self) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.first_link_joint)
            .expect("the arm multibody exists");
        let ndofs = mb.ndofs();
        let mut disp = [0.0f32; MAX_JOINTS];
        let mut any = false;
        for id in 1..mb.num_links() {
            let link = mb.link(id).expect("link exists");
            let i = id - 1;
            let dof = link.assembly_id();
            let q = link.joint().coords()[DIM];
            let (lo, hi) = (self.lower[i] as f32, self.upper[i] as f32);
            let clamped = q.clamp(lo, hi);
            if clamped != q {
                disp[dof] = clamped - q;
                any = true;
                let v = &mut mb.generalized_velocity_mut()[dof];
                if (q > hi && *v > 0.0) || (q < lo && *v < 0.0) {
                    *v = 0.0;
                }
            }
        }
        if any {
            mb.apply_displacements(&disp[..ndofs]);
            mb.forward_kinematics(&self.world.bodies, true);
            mb.update_rigid_bodies(&mut self.world.bodies, true);
        }
    }
}
