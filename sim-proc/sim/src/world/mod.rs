//! The per-frame simulation API: one car on one segment of a town.
//!
//! ```text
//! let mut w = World::new(&town, 0, &WorldConfig::default())?;
//! loop {
//!     let a = w.autopilot_steer();        // the auto-pilot's steering for this frame
//!     let out = w.step(a)?;               // apply a steering (auto-pilot or learner)
//!     if out.done { break; }
//! }
//! ```
//! Each `step` advances `dt` (0.05 s) in `substeps` physics sub-steps. The
//! speed is always held by the longitudinal PID; only steering is external.
//! Determinism: the physics world is rebuilt from the town on every reset,
//! so a town, segment and steering sequence give bit-identical states.

mod autopilot;
mod config;
mod physics;

pub use autopilot::{heading_error, rate_limit, LateralController, LongitudinalController, Pid, WaypointQueue};
pub use config::{Autopilot, PidForm, PidGains, Planner, StartOffset, UnknownAutopilot, VehicleParams, WorldConfig, WorldConfigError};
pub use physics::Obstacle;

use std::sync::Arc;

use rapier3d::prelude::PhysicsWorld;

use crate::town::{Polyline, Pose2, Town, TownError};
use physics::Car;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Town(#[from] TownError),
    #[error("invalid world config: {0}")]
    Config(#[from] config::WorldConfigError),
    #[error("steering {0} is not finite")]
    BadSteer(f32),
    #[error("segment {segment} already finished ({reason}); call reset_to_segment")]
    Finished { segment: usize, reason: &'static str },
}

/// Something that happened during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The body hit an obstacle, or a wheel mounted a curb.
    Collision { with: Obstacle },
    /// Distance from the route exceeded `offroad_limit`.
    OffRoad { distance: f32 },
    /// The segment's time budget ran out.
    Timeout,
    /// The end of the route was reached.
    Completed,
}

impl Event {
    /// Short name for logs and CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Event::Collision { .. } => "collision",
            Event::OffRoad { .. } => "offroad",
            Event::Timeout => "timeout",
            Event::Completed => "completed",
        }
    }
}

/// The car's state after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Frames stepped since the segment's start.
    pub frame: u64,
    /// Simulated time since the segment's start (seconds).
    pub time: f64,
    /// Planar pose of the chassis centre.
    pub pose: Pose2,
    /// Height of the chassis centre (metres).
    pub z: f32,
    /// Pitch and roll of the chassis (radians), for the camera.
    pub pitch: f32,
    pub roll: f32,
    /// Forward speed (m/s).
    pub speed: f32,
    /// Steering applied during the last step, in [-1, 1] (left positive).
    pub steer: f32,
    /// Longitudinal command of the last step (throttle > 0, brake < 0).
    pub throttle: f32,
    /// Distance travelled along the route (metres) and its length.
    pub progress: f32,
    pub route_length: f32,
    /// Distance from the route polyline (metres).
    pub route_distance: f32,
}

/// Result of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutcome {
    pub state: VehicleState,
    /// Events raised in this step (collision and off-road may repeat).
    pub events: Vec<Event>,
    /// Whether the segment ended (completion, time-out, collision, off-road).
    pub done: bool,
}

/// The start pose of `segment` moved by the jitter of `seed` (0: unmoved)
/// within `bounds`.
fn jittered_start(start: Pose2, seed: u64, segment: usize, bounds: config::StartOffset) -> Pose2 {
    use rand::{Rng, SeedableRng};
    if seed == 0 {
        return start;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ segment as u64);
    let side = rng.random_range(-1.0..=1.0f32) * bounds.lateral_m;
    let yaw = rng.random_range(-1.0..=1.0f32) * bounds.yaw_deg.to_radians();
    Pose2 { x: start.x - side * start.yaw.sin(), y: start.y + side * start.yaw.cos(), yaw: start.yaw + yaw }
}

/// One car on one segment of a town.
pub struct World {
    town: Arc<Town>,
    config: WorldConfig,
    segment: usize,
    physics: PhysicsWorld,
    car: Car,
    route: Polyline,
    /// Route edge of the last projection, so projection stays local.
    route_edge: usize,
    lateral: LateralController,
    longitudinal: LongitudinalController,
    waypoints: WaypointQueue,
    /// The wheels' normalised steering angle, following the command at the
    /// input rates.
    wheel_steer: f32,
    state: VehicleState,
    /// Auto-pilot steering for the current state.
    autopilot: f32,
    /// Longitudinal command for the next step.
    throttle: f32,
    finished: Option<&'static str>,
    timeout_s: f64,
}

impl World {
    /// Places the car at the start of segment `segment` of `town`.
    pub fn new(town: &Town, segment: usize, config: &WorldConfig) -> Result<World, SimError> {
        World::with_shared_town(Arc::new(town.clone()), segment, config)
    }

    /// As [`World::new`], sharing an already loaded town (no copy).
    pub fn with_shared_town(town: Arc<Town>, segment: usize, config: &WorldConfig) -> Result<World, SimError> {
        config.validate()?;
        let seg = town.segment(segment)?;
        let mut physics = physics::empty_world(config);
        physics::add_static_colliders(&mut physics, &town);
        let start = jittered_start(seg.start, config.start_jitter, segment, config.start_offset);
        let car = physics::spawn_car(&mut physics, start, &config.vehicle);
        let route = Polyline::new(seg.route.clone());
        let route_length = route.length();
        let target = config.target_speed_kmh / 3.6;
        let waypoints = WaypointQueue::new(&route, config.lookahead());
        let timeout_s = f64::from(config.timeout_factor * route_length / target + config.timeout_margin_s);
        let state = VehicleState {
            frame: 0,
            time: 0.0,
            pose: start,
            z: car.ride_height,
            pitch: 0.0,
            roll: 0.0,
            speed: 0.0,
            steer: 0.0,
            throttle: 0.0,
            progress: 0.0,
            route_length,
            route_distance: 0.0,
        };
        let mut world = World {
            town,
            config: config.clone(),
            segment,
            physics,
            car,
            route,
            route_edge: 0,
            lateral: LateralController::new(config.lateral, config.dt, config.pid_form),
            longitudinal: LongitudinalController::new(config.longitudinal, config.dt, config.pid_form),
            waypoints,
            wheel_steer: 0.0,
            state,
            autopilot: 0.0,
            throttle: 0.0,
            finished: None,
            timeout_s,
        };
        world.update_controllers();
        Ok(world)
    }

    /// Restarts on segment `index` with a freshly built physics world.
    pub fn reset_to_segment(&mut self, index: usize) -> Result<VehicleState, SimError> {
        *self = World::with_shared_town(Arc::clone(&self.town), index, &self.config)?;
        Ok(self.state)
    }

    pub fn town(&self) -> &Town {
        &self.town
    }

    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    pub fn segment_index(&self) -> usize {
        self.segment
    }

    pub fn state(&self) -> VehicleState {
        self.state
    }

    /// The auto-pilot's steering for the current state, in [-1, 1]
    /// (left positive). Pure: its PID advances once per `step`.
    pub fn autopilot_steer(&self) -> f32 {
        self.autopilot
    }

    /// Whether the segment has ended.
    pub fn is_done(&self) -> bool {
        self.finished.is_some()
    }

    /// Applies `steer` (clamped to [-1, 1]) for one control period.
    pub fn step(&mut self, steer: f32) -> Result<StepOutcome, SimError> {
        if let Some(reason) = self.finished {
            return Err(SimError::Finished { segment: self.segment, reason });
        }
        if !steer.is_finite() {
            return Err(SimError::BadSteer(steer));
        }
        let steer = steer.clamp(-1.0, 1.0);
        let v = &self.config.vehicle;
        let (drive, brake) = if self.throttle >= 0.0 { (self.throttle * v.max_engine_force, 0.0) } else { (0.0, -self.throttle * v.max_brake) };
        let dt = self.config.substep_dt();
        let mut hit = None;
        for _ in 0..self.config.substeps.max(1) {
            let (rise, fall) = (self.config.steer_rise_rate, self.config.steer_fall_rate);
            self.wheel_steer = rate_limit(self.wheel_steer, steer, rise, fall, dt);
            let wheel_angle = self.wheel_steer * v.max_steer_deg.to_radians();
            let c = self.car.substep(&mut self.physics, wheel_angle, drive, brake, dt);
            if let Some(o) = c.body_hit {
                hit = Some(o);
            } else if c.wheel_on_curb && hit.is_none() {
                hit = Some(Obstacle::Curb);
            }
        }
        self.state.frame += 1;
        self.state.time = self.state.frame as f64 * f64::from(self.config.dt);
        self.state.steer = steer;
        self.state.throttle = self.throttle;
        self.read_body();

        let mut events = Vec::new();
        if let Some(with) = hit {
            events.push(Event::Collision { with });
        }
        if self.state.route_distance > self.config.offroad_limit {
            events.push(Event::OffRoad { distance: self.state.route_distance });
        }
        if self.state.route_length - self.state.progress <= self.config.completion_distance {
            events.push(Event::Completed);
        } else if self.state.time >= self.timeout_s {
            events.push(Event::Timeout);
        }
        if let Some(e) = events.first() {
            self.finished = Some(e.name());
        }
        self.update_controllers();
        Ok(StepOutcome { state: self.state, events, done: self.finished.is_some() })
    }

    /// Benchmark baseline: the bare rapier pipeline for one control period
    /// (`substeps` world steps; no vehicle controller, auto-pilot or events).
    #[doc(hidden)]
    pub fn bench_bare_physics_steps(&mut self) {
        for _ in 0..self.config.substeps.max(1) {
            self.physics.step();
        }
    }

    /// Reads pose and speed from the chassis and projects onto the route.
    fn read_body(&mut self) {
        let body = &self.physics.bodies[self.car.body];
        let t = body.translation();
        let rot = *body.rotation();
        let fwd = rot * rapier3d::prelude::Vector::X;
        let left = rot * rapier3d::prelude::Vector::Y;
        let yaw = fwd.y.atan2(fwd.x);
        self.state.pose = Pose2 { x: t.x, y: t.y, yaw };
        self.state.z = t.z;
        self.state.pitch = (-fwd.z).asin();
        self.state.roll = left.z.asin();
        self.state.speed = body.linvel().dot(fwd);
        let pos = [t.x, t.y];
        // Search a window around the last projection so loops and hairpins
        // cannot make the projection jump.
        let from = self.route_edge.saturating_sub(5);
        let p = self.route.project_range(pos, from, self.route_edge + 10);
        self.route_edge = p.edge;
        self.state.progress = p.s;
        self.state.route_distance = p.distance;
    }

    /// Advances the auto-pilot and the cruise control for the current state.
    fn update_controllers(&mut self) {
        let s = &self.state;
        let pos = [s.pose.x, s.pose.y];
        let target = match self.config.planner {
            Planner::Waypoints => self.waypoints.target(),
            Planner::Continuous => {
                let lookahead = self.config.lookahead().max(self.config.min_lookahead);
                self.route.point_at(s.progress + lookahead)
            }
        };
        self.autopilot = self.lateral.steer(pos, s.pose.yaw, target);
        self.waypoints.purge(pos);
        self.throttle = self.longitudinal.control(self.config.target_speed_kmh, s.speed * 3.6);
    }
}
