//! The rapier3d scene: flat ground, curb/sidewalk blocks, prop colliders
//! and the ray-cast vehicle. z is up (gravity -z), x forward on the car.

use rapier3d::control::{DynamicRayCastVehicleController, WheelTuning};
use rapier3d::prelude::*;

use super::config::{VehicleParams, WorldConfig};
use crate::town::{Pose2, PropKind, Town};

/// What a static collider is, stored in its `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Obstacle {
    Ground = 0,
    Curb = 1,
    Building = 2,
    Tree = 3,
    Pole = 4,
    Fence = 5,
}

impl Obstacle {
    fn from_user_data(d: u128) -> Self {
        match d {
            1 => Self::Curb,
            2 => Self::Building,
            3 => Self::Tree,
            4 => Self::Pole,
            5 => Self::Fence,
            _ => Self::Ground,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Self::Ground => "ground",
            Self::Curb => "curb",
            Self::Building => "building",
            Self::Tree => "tree",
            Self::Pole => "pole",
            Self::Fence => "fence",
        }
    }
}

/// Longest curb block (metres); shorter where the road bends.
const CURB_PIECE: f32 = 10.0;

/// Adds the town's static colliders.
pub fn add_static_colliders(world: &mut PhysicsWorld, town: &Town) {
    let b = town.bounds;
    let (cx, cy) = (0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1]));
    let size = b.size();
    let ground = ColliderBuilder::cuboid(0.5 * size[0] + 200.0, 0.5 * size[1] + 200.0, 0.5)
        .translation(Vector::new(cx, cy, -0.5))
        .friction(1.0)
        .user_data(Obstacle::Ground as u128);
    world.insert_collider(ground, None);

    for road in &town.roads {
        let Some(sw) = road.sidewalk else { continue };
        let offset = road.paved_half_width() + 0.5 * sw.width;
        for side in [1.0f32, -1.0] {
            let line = crate::geometry::route::offset_along_normals(&road.centerline, side * offset);
            for (a, b) in curb_pieces(&line) {
                add_box(world, a, b, sw.width, sw.curb_height, Obstacle::Curb);
            }
        }
    }
    // A junction's curbs carry their sidewalk on the left.
    for junction in &town.junctions {
        let Some(sw) = junction.sidewalk else { continue };
        for curb in &junction.curbs {
            let line = crate::geometry::route::offset_along_normals(curb, 0.5 * sw.width);
            for (a, b) in curb_pieces(&line) {
                add_box(world, a, b, sw.width, sw.curb_height, Obstacle::Curb);
            }
        }
    }
    for prop in &town.props {
        let [x, y] = prop.position;
        let rot = Vector::new(0.0, 0.0, prop.yaw);
        let builder = match prop.kind {
            PropKind::Building { w, d, h } | PropKind::Barn { w, d, h } => {
                ColliderBuilder::cuboid(0.5 * w, 0.5 * d, 0.5 * h).translation(Vector::new(x, y, 0.5 * h)).rotation(rot).user_data(Obstacle::Building as u128)
            }
            PropKind::Tree { height, .. } => trunk(x, y, height, 0.3, Obstacle::Tree),
            PropKind::Pole { height } => trunk(x, y, height, 0.15, Obstacle::Pole),
            PropKind::Fence { length, height } => ColliderBuilder::cuboid(0.5 * length, 0.05, 0.5 * height)
                .translation(Vector::new(x, y, 0.5 * height))
                .rotation(rot)
                .user_data(Obstacle::Fence as u128),
            PropKind::Field { .. } => continue,
        };
        world.insert_collider(builder, None);
    }
}

fn trunk(x: f32, y: f32, height: f32, radius: f32, kind: Obstacle) -> ColliderBuilder {
    // Cylinders are along local y: rotate them upright.
    ColliderBuilder::cylinder(0.5 * height, radius)
        .translation(Vector::new(x, y, 0.5 * height))
        .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
        .user_data(kind as u128)
}

/// Splits a polyline into nearly straight pieces for box colliders.
fn curb_pieces(line: &[[f32; 2]]) -> Vec<([f32; 2], [f32; 2])> {
    let mut out = Vec::new();
    let mut start = 0;
    while start + 1 < line.len() {
        let h0 = heading(line[start], line[start + 1]);
        let mut end = start + 1;
        while end + 1 < line.len() {
            let len = crate::geometry::route::length(&line[start..=end + 1]);
            let dh = crate::town::wrap_angle(heading(line[end], line[end + 1]) - h0).abs();
            if len > CURB_PIECE || dh > 4f32.to_radians() {
                break;
            }
            end += 1;
        }
        out.push((line[start], line[end]));
        start = end;
    }
    out
}

fn heading(a: [f32; 2], b: [f32; 2]) -> f32 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

fn add_box(world: &mut PhysicsWorld, a: [f32; 2], b: [f32; 2], width: f32, height: f32, kind: Obstacle) {
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    if len < 1e-3 {
        return;
    }
    // Slightly longer than the chord so pieces overlap at bends.
    let c = ColliderBuilder::cuboid(0.5 * len + 0.3, 0.5 * width, 0.5 * height)
        .translation(Vector::new(0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * height))
        .rotation(Vector::new(0.0, 0.0, heading(a, b)))
        .user_data(kind as u128);
    world.insert_collider(c, None);
}

/// The car: chassis body, its collider and the wheel controller.
pub struct Car {
    pub body: RigidBodyHandle,
    pub collider: ColliderHandle,
    pub controller: DynamicRayCastVehicleController,
    /// Height of the chassis centre above the ground at rest.
    pub ride_height: f32,
}

/// Spawns the car at `pose`, resting on its suspension.
pub fn spawn_car(world: &mut PhysicsWorld, pose: Pose2, v: &VehicleParams) -> Car {
    let body_half_h = 0.25 * v.height;
    // Chassis bottom at the wheel attachment; wheels hang below.
    let static_compression = 9.81 / (4.0 * v.suspension_stiffness);
    let ride_height = body_half_h + v.suspension_rest_length - static_compression + v.wheel_radius;
    let body = RigidBodyBuilder::dynamic()
        .translation(Vector::new(pose.x, pose.y, ride_height))
        .rotation(Vector::new(0.0, 0.0, pose.yaw))
        .angular_damping(0.5)
        .can_sleep(false);
    let collider = ColliderBuilder::cuboid(0.5 * v.length, 0.5 * v.width, body_half_h).mass(v.mass).friction(0.3).active_events(ActiveEvents::empty());
    let (body, collider) = world.insert(body, collider);
    let tuning = WheelTuning {
        suspension_stiffness: v.suspension_stiffness,
        suspension_compression: v.suspension_compression,
        suspension_damping: v.suspension_damping,
        max_suspension_travel: 0.25,
        side_friction_stiffness: v.side_friction_stiffness,
        friction_slip: v.friction_slip,
        max_suspension_force: 4.0 * v.mass * 9.81,
    };
    let mut controller = DynamicRayCastVehicleController::new(body);
    controller.index_up_axis = 2;
    controller.index_forward_axis = 0;
    let (hx, hy) = (0.5 * v.wheelbase, 0.5 * v.track);
    for (x, y) in [(hx, hy), (hx, -hy), (-hx, hy), (-hx, -hy)] {
        controller.add_wheel(Vector::new(x, y, -body_half_h), -Vector::Z, -Vector::Y, v.suspension_rest_length, v.wheel_radius, &tuning);
    }
    Car { body, collider, controller, ride_height }
}

/// Contacts of one physics sub-step that matter for events.
#[derive(Debug, Default, Clone, Copy)]
pub struct Contacts {
    /// The chassis touched something other than the ground.
    pub body_hit: Option<Obstacle>,
    /// A wheel rests on a curb / sidewalk.
    pub wheel_on_curb: bool,
}

impl Car {
    /// Applies steering (wheel angle, radians, left positive), drive force
    /// and brake, then advances the physics by one sub-step.
    pub fn substep(&mut self, world: &mut PhysicsWorld, wheel_angle: f32, drive: f32, brake: f32, dt: f32) -> Contacts {
        let wheels = self.controller.wheels_mut();
        for (i, w) in wheels.iter_mut().enumerate() {
            let front = i < 2;
            w.steering = if front { wheel_angle } else { 0.0 };
            w.engine_force = if front { 0.0 } else { 0.5 * drive };
            w.brake = brake;
        }
        let q = world.broad_phase.as_query_pipeline_mut(
            world.narrow_phase.query_dispatcher(),
            &mut world.bodies,
            &mut world.colliders,
            QueryFilter::exclude_dynamic().exclude_rigid_body(self.body),
        );
        self.controller.update_vehicle(dt, q);
        world.step();
        let mut contacts = Contacts::default();
        for pair in world.contact_pairs_with(self.collider) {
            if !pair.has_any_active_contact() {
                continue;
            }
            let other = if pair.collider1 == self.collider { pair.collider2 } else { pair.collider1 };
            if let Some(c) = world.colliders.get(other) {
                let kind = Obstacle::from_user_data(c.user_data);
                if kind != Obstacle::Ground {
                    contacts.body_hit = Some(kind);
                }
            }
        }
        contacts.wheel_on_curb = self.controller.wheels().iter().any(|w| {
            w.raycast_info().ground_object.and_then(|h| world.colliders.get(h)).is_some_and(|c| Obstacle::from_user_data(c.user_data) == Obstacle::Curb)
        });
        contacts
    }
}

/// A world with only the physics configured (gravity -z, sub-step dt).
pub fn empty_world(cfg: &WorldConfig) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = cfg.substep_dt();
    world
}
