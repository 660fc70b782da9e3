//! World, vehicle and controller parameters (TOML-loadable, all defaulted).

use serde::{Deserialize, Serialize};

/// Gains of a PID controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    pub kp: f32,
    pub kd: f32,
    pub ki: f32,
}

/// How a PID's derivative and integral reach its gains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PidForm {
    /// CARLA 0.9.8's `_pid_control`, which scales both by dt a second time
    /// (`K_D * de / dt / dt`, `K_I * sum(e) * dt * dt`): with K_D 0.2 at
    /// 20 Hz a heading error that jumps by 0.01 rad adds 0.8 of steering.
    #[default]
    Carla098,
    /// `K_P e + K_D de/dt + K_I sum(e) dt`.
    Textbook,
}

/// Where the lateral PID aims.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planner {
    /// CARLA 0.9.8's LocalPlanner: a queue of waypoints one second apart at
    /// the target speed; the target is the next one not yet within 0.9 of
    /// that spacing ([`crate::world::WaypointQueue`]).
    #[default]
    Waypoints,
    /// The route point one second ahead of the car's projection (at least
    /// `min_lookahead`), moving smoothly with the car.
    Continuous,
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
    /// Lateral PID on the heading error to the target point, in CARLA
    /// 0.9.8's form; the default is the tuned auto-pilot of docs/sim.md
    /// ("Tuning the auto-pilot"), [`Autopilot::Carla098`] the untuned one.
    pub lateral: PidGains,
    /// Longitudinal PID on the speed error in km/h, output throttle/brake.
    pub longitudinal: PidGains,
    /// Both PIDs' discrete form.
    pub pid_form: PidForm,
    /// How the lateral PID's target point is chosen.
    pub planner: Planner,
    /// Shortest look-ahead distance (metres) of the continuous planner.
    pub min_lookahead: f32,
    /// Waypoint spacing of the waypoint planner and look-ahead distance of
    /// the continuous one (metres); 0 is the distance covered in one second
    /// at the target speed, CARLA 0.9.8's sampling radius.
    pub lookahead_m: f32,
    /// UE4's steering input rates (per second), which CARLA's cars apply
    /// between the steering command and the wheels: rising magnitude 2.5,
    /// falling 5.0 (`FVehicleInputRate` defaults).
    pub steer_rise_rate: f32,
    pub steer_fall_rate: f32,
    /// Seed of a random start pose per segment (0: the segment's own start):
    /// up to `start_offset` off the segment's start, drawn from (seed,
    /// segment), so training runs can differ by chance alone, or start off
    /// the path far enough to show a recovery.
    pub start_jitter: u64,
    /// Bounds of the start-pose jitter.
    pub start_offset: StartOffset,
    /// Distance from the route above which the car has left the road (metres).
    pub offroad_limit: f32,
    /// Time-out: `timeout_factor` x (route length / target speed) + `timeout_margin_s`.
    pub timeout_factor: f32,
    pub timeout_margin_s: f32,
    /// Distance before the route's end at which the segment is completed.
    pub completion_distance: f32,
    pub vehicle: VehicleParams,
}

/// The auto-pilot's lateral controller, as a named preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Autopilot {
    /// Tuned on the training towns as the thesis tuned CARLA's PID to damp
    /// its bursts (docs/sim.md, "Tuning the auto-pilot").
    #[default]
    Tuned,
    /// The same tuning's choice when the urban segments went through the
    /// junctions (look-ahead 3 m, K_P 0.75): the auto-pilot of the
    /// junction-town results, for rerunning them (`town1+junctions`).
    TunedJunctions,
    /// CARLA 0.9.8's LocalPlanner with K_P 1.0: waypoints one second apart
    /// and K_D 0.01, whose derivative kick at every waypoint switch gives
    /// the bursts of near-maximum steering (the world of the results before
    /// the junction towns).
    #[serde(rename = "carla-0.9.8")]
    Carla098,
}

impl Autopilot {
    /// Planner, look-ahead and lateral gains of the preset.
    pub fn apply(self, config: &mut WorldConfig) {
        let (planner, lookahead_m, lateral) = match self {
            Autopilot::Tuned => (TUNED_PLANNER, TUNED_LOOKAHEAD_M, TUNED_LATERAL),
            Autopilot::TunedJunctions => (Planner::Continuous, 3.0, PidGains { kp: 0.75, kd: 0.0, ki: 1.4 }),
            Autopilot::Carla098 => (Planner::Waypoints, 0.0, PidGains { kp: 1.0, kd: 0.01, ki: 1.4 }),
        };
        config.planner = planner;
        config.lookahead_m = lookahead_m;
        config.lateral = lateral;
    }

    /// The world configuration with this auto-pilot and every other value default.
    pub fn world(self) -> WorldConfig {
        let mut c = WorldConfig::default();
        self.apply(&mut c);
        c
    }

    pub fn name(self) -> &'static str {
        match self {
            Autopilot::Tuned => "tuned",
            Autopilot::TunedJunctions => "tuned-junctions",
            Autopilot::Carla098 => "carla-0.9.8",
        }
    }
}

impl std::fmt::Display for Autopilot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An auto-pilot name that is none of the presets.
#[derive(Debug, Clone, thiserror::Error)]
#[error("unknown auto-pilot {0:?}; valid: tuned, tuned-junctions, carla-0.9.8")]
pub struct UnknownAutopilot(pub String);

impl std::str::FromStr for Autopilot {
    type Err = UnknownAutopilot;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "tuned" => Ok(Autopilot::Tuned),
            "tuned-junctions" => Ok(Autopilot::TunedJunctions),
            "carla-0.9.8" => Ok(Autopilot::Carla098),
            other => Err(UnknownAutopilot(other.to_string())),
        }
    }
}

/// The tuned auto-pilot, chosen by `sim-proc tune-autopilot` on the
/// training towns (docs/sim.md, "Tuning the auto-pilot").
pub const TUNED_PLANNER: Planner = Planner::Continuous;
/// 0: one second of travel at the target speed, 5.6 m at 20 km/h.
pub const TUNED_LOOKAHEAD_M: f32 = 0.0;
pub const TUNED_LATERAL: PidGains = PidGains { kp: 0.5, kd: 0.0, ki: 1.4 };

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            dt: 0.05,
            substeps: 3,
            target_speed_kmh: 20.0,
            lateral: TUNED_LATERAL,
            longitudinal: PidGains { kp: 1.0, kd: 0.0, ki: 1.0 },
            pid_form: PidForm::Carla098,
            planner: TUNED_PLANNER,
            min_lookahead: 3.0,
            lookahead_m: TUNED_LOOKAHEAD_M,
            steer_rise_rate: 2.5,
            steer_fall_rate: 5.0,
            start_jitter: 0,
            start_offset: StartOffset::default(),
            offroad_limit: 3.0,
            timeout_factor: 2.0,
            timeout_margin_s: 10.0,
            completion_distance: 1.0,
            vehicle: VehicleParams::default(),
        }
    }
}

/// Largest offsets of a jittered start pose from the segment's start, each
/// drawn uniformly within ±its bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartOffset {
    /// Sideways (metres).
    pub lateral_m: f32,
    /// In heading (degrees).
    pub yaw_deg: f32,
}

impl Default for StartOffset {
    /// Enough to tell two training runs apart, not enough to need a
    /// recovery: the auto-pilot's command stays within its straight-road
    /// range (docs/sim.md, "Start-pose jitter").
    fn default() -> Self {
        Self { lateral_m: 0.5, yaw_deg: 3.0 }
    }
}

/// Largest heading offset a start pose may have (degrees): beyond it the
/// car starts across its lane rather than off its path.
pub const MAX_START_YAW_DEG: f32 = 30.0;

impl WorldConfig {
    /// Physics sub-step length (seconds).
    pub fn substep_dt(&self) -> f32 {
        self.dt / self.substeps.max(1) as f32
    }

    /// Waypoint spacing / look-ahead distance in metres (`lookahead_m`, or
    /// one second at the target speed when it is 0).
    pub fn lookahead(&self) -> f32 {
        if self.lookahead_m > 0.0 {
            self.lookahead_m
        } else {
            self.target_speed_kmh / 3.6
        }
    }

    /// Checks the limits the rest of the code relies on.
    pub fn validate(&self) -> Result<(), WorldConfigError> {
        use WorldConfigError as E;
        // Each check also rejects NaN.
        if self.dt.is_nan() || self.dt <= 0.0 {
            return Err(E::Dt(self.dt));
        }
        if self.substep_dt() > 1.0 / 60.0 + 1e-6 {
            return Err(E::Substep { substep: self.substep_dt(), dt: self.dt, substeps: self.substeps });
        }
        if self.target_speed_kmh.is_nan() || self.target_speed_kmh <= 0.0 {
            return Err(E::TargetSpeed(self.target_speed_kmh));
        }
        if !(self.steer_rise_rate > 0.0 && self.steer_fall_rate > 0.0) {
            return Err(E::SteerRates { rise: self.steer_rise_rate, fall: self.steer_fall_rate });
        }
        if self.lookahead_m.is_nan() || self.lookahead_m < 0.0 {
            return Err(E::Lookahead(self.lookahead_m));
        }
        if self.offroad_limit.is_nan() || self.offroad_limit <= 0.0 {
            return Err(E::OffroadLimit(self.offroad_limit));
        }
        let StartOffset { lateral_m, yaw_deg } = self.start_offset;
        // A start beyond the off-road limit would end the segment at once.
        if !(lateral_m >= 0.0 && lateral_m < self.offroad_limit && (0.0..=MAX_START_YAW_DEG).contains(&yaw_deg)) {
            return Err(E::StartOffset { lateral_m, yaw_deg, offroad_limit: self.offroad_limit });
        }
        Ok(())
    }
}

/// A world configuration outside the limits the simulation relies on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldConfigError {
    #[error("dt must be positive, got {0}")]
    Dt(f32),
    #[error("physics sub-step {substep:.4} s exceeds 1/60 s: raise substeps (dt {dt} s, substeps {substeps})")]
    Substep { substep: f32, dt: f32, substeps: u32 },
    #[error("target_speed_kmh must be positive, got {0}")]
    TargetSpeed(f32),
    #[error("steering input rates must be positive, got rise {rise} and fall {fall}")]
    SteerRates { rise: f32, fall: f32 },
    #[error("lookahead_m must be 0 (one second) or positive, got {0}")]
    Lookahead(f32),
    #[error("offroad_limit must be positive, got {0}")]
    OffroadLimit(f32),
    #[error(
        "start_offset must be 0 <= lateral_m < offroad_limit ({offroad_limit} m) and 0 <= yaw_deg <= {MAX_START_YAW_DEG}, got {lateral_m} m and {yaw_deg} deg"
    )]
    StartOffset { lateral_m: f32, yaw_deg: f32, offroad_limit: f32 },
}
