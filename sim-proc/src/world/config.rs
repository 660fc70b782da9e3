//! World, vehicle and controller parameters (TOML-loadable, all defaulted).

use serde::{Deserialize, Serialize};

/// Gains of a PID controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    pub kp: f32,
    pub kd: f32,
    pub ki: f32,
}

/// Mass, size and tyre/suspension tuning of the car (a mid-size sedan).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VehicleParams {
    pub mass: f32,
    /// Body length, width and height (metres).
    pub length: f32,
    pub width: f32,
    pub height: f32,
    pub wheelbase: f32,
    pub track: f32,
    pub wheel_radius: f32,
    /// Front wheel angle at steering input ±1 (degrees; CARLA's cars use 70).
    pub max_steer_deg: f32,
    /// Total drive force at full throttle, on the rear wheels (newtons).
    pub max_engine_force: f32,
    /// Brake impulse scale per wheel at full brake.
    pub max_brake: f32,
    pub suspension_rest_length: f32,
    pub suspension_stiffness: f32,
    pub suspension_compression: f32,
    pub suspension_damping: f32,
    pub friction_slip: f32,
    pub side_friction_stiffness: f32,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass: 1500.0,
            length: 4.6,
            width: 1.8,
            height: 1.4,
            wheelbase: 2.8,
            track: 1.55,
            wheel_radius: 0.33,
            max_steer_deg: 70.0,
            max_engine_force: 4000.0,
            max_brake: 60.0,
            suspension_rest_length: 0.3,
            suspension_stiffness: 30.0,
            suspension_compression: 2.3,
            suspension_damping: 4.4,
            friction_slip: 1.5,
            side_friction_stiffness: 1.0,
        }
    }
}

/// Everything a [`crate::world::World`] needs besides the town.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WorldConfig {
    /// Control period (seconds): one `step` advances this much.
    pub dt: f32,
    /// Physics sub-steps per control period (each at most 1/60 s).
    pub substeps: u32,
    /// Cruise speed held by the longitudinal PID (km/h).
    pub target_speed_kmh: f32,
    /// Lateral PID on the heading error to the look-ahead waypoint
    /// (CARLA 0.9.8 LocalPlanner defaults).
    pub lateral: PidGains,
    /// Longitudinal PID on the speed error in km/h, output throttle/brake.
    pub longitudinal: PidGains,
    /// Shortest look-ahead distance (metres); the look-ahead is otherwise
    /// the distance covered in one second at the target speed.
    pub min_lookahead: f32,
    /// Distance from the route above which the car has left the road (metres).
    pub offroad_limit: f32,
    /// Time-out: `timeout_factor` x (route length / target speed) + `timeout_margin_s`.
    pub timeout_factor: f32,
    pub timeout_margin_s: f32,
    /// Distance before the route's end at which the segment is completed.
    pub completion_distance: f32,
    pub vehicle: VehicleParams,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            dt: 0.05,
            substeps: 3,
            target_speed_kmh: 20.0,
            lateral: PidGains { kp: 1.95, kd: 0.2, ki: 0.07 },
            longitudinal: PidGains { kp: 1.0, kd: 0.0, ki: 1.0 },
            min_lookahead: 3.0,
            offroad_limit: 3.0,
            timeout_factor: 2.0,
            timeout_margin_s: 10.0,
            completion_distance: 1.0,
            vehicle: VehicleParams::default(),
        }
    }
}

impl WorldConfig {
    /// Physics sub-step length (seconds).
    pub fn substep_dt(&self) -> f32 {
        self.dt / self.substeps.max(1) as f32
    }

    /// Checks the limits the rest of the code relies on.
    pub fn validate(&self) -> Result<(), String> {
        // Each check also rejects NaN.
        if self.dt.is_nan() || self.dt <= 0.0 {
            return Err(format!("dt must be positive, got {}", self.dt));
        }
        if self.substep_dt() > 1.0 / 60.0 + 1e-6 {
            return Err(format!(
                "physics sub-step {:.4} s exceeds 1/60 s: raise substeps (dt {} s, substeps {})",
                self.substep_dt(),
                self.dt,
                self.substeps
            ));
        }
        if self.target_speed_kmh.is_nan() || self.target_speed_kmh <= 0.0 {
            return Err(format!("target_speed_kmh must be positive, got {}", self.target_speed_kmh));
        }
        if self.offroad_limit.is_nan() || self.offroad_limit <= 0.0 {
            return Err(format!("offroad_limit must be positive, got {}", self.offroad_limit));
        }
        Ok(())
    }
}
