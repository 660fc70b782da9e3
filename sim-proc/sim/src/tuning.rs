//! The structured search of the auto-pilot's lateral controller, as the
//! thesis tuned CARLA's PID "by changing parameters in a structured fashion
//! until an acceptable performance had been reached" (section 4.3): a grid
//! of planners, look-aheads and gains, each driven over every segment of
//! the training towns, scored by a stated objective (docs/sim.md, "Tuning
//! the auto-pilot").

use std::sync::Arc;

use crate::drive::{drive_segment, SteeringStats};
use crate::town::{SegmentKind, Town};
use crate::world::{PidGains, Planner, SimError, WorldConfig};

/// One point of the grid: where the lateral PID aims and its gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub planner: Planner,
    /// Waypoint spacing or look-ahead (metres; 0: one second at the target speed).
    pub lookahead_m: f32,
    pub lateral: PidGains,
}

impl Candidate {
    /// The default world with this controller.
    pub fn world(&self) -> WorldConfig {
        WorldConfig { planner: self.planner, lookahead_m: self.lookahead_m, lateral: self.lateral, ..WorldConfig::default() }
    }

    /// `waypoints 5.6 m, K_P 1.00 K_D 0.010 K_I 1.4`.
    pub fn label(&self) -> String {
        let planner = match self.planner {
            Planner::Waypoints => "waypoints",
            Planner::Continuous => "look-ahead",
        };
        let l = self.world().lookahead();
        format!("{planner} {l:.1} m, K_P {:.2} K_D {:.3} K_I {:.1}", self.lateral.kp, self.lateral.kd, self.lateral.ki)
    }
}

/// The grid: CARLA 0.9.8's waypoint queue at its own spacing (one second,
/// 5.6 m at 20 km/h), at half and a quarter of it, and a continuous
/// look-ahead of one second and of 3 m; K_P from 0.5 to CARLA's 1.95; K_D
/// from 0 to CARLA's 0.01. K_I stays at CARLA's 1.4: in CARLA 0.9.8's
/// form it adds 1.4 x dt² x the sum of ten errors, nothing measurable.
pub fn grid() -> Vec<Candidate> {
    let places = [(Planner::Waypoints, 0.0), (Planner::Waypoints, 2.8), (Planner::Waypoints, 1.4), (Planner::Continuous, 0.0), (Planner::Continuous, 3.0)];
    let mut out = Vec::new();
    for (planner, lookahead_m) in places {
        for kp in [0.5, 0.75, 1.0, 1.5, 1.95] {
            for kd in [0.0, 0.001, 0.003, 0.01] {
                out.push(Candidate { planner, lookahead_m, lateral: PidGains { kp, kd, ki: 1.4 } });
            }
        }
    }
    out
}

/// What the auto-pilot did on one town.
#[derive(Debug, Clone, PartialEq)]
pub struct TownScore {
    pub town: String,
    pub segments: usize,
    pub completed: usize,
    pub frames: usize,
    /// Steering command magnitudes over the turn segments.
    pub turns: SteeringStats,
    /// Share of all frames with |command| above 0.9 (the bursts).
    pub above_0_9: f64,
    /// Mean frame-to-frame change of the command inside turn segments: a
    /// sawtooth at every waypoint switch makes it large, a label that is a
    /// function of the view keeps it small.
    pub turn_step: f64,
    /// Frame-to-frame changes above 0.1 per 100 frames (docs/protocol.md).
    pub jumps_per_100: f64,
    /// Largest distance from the route (metres).
    pub max_route_distance: f32,
}

/// Drives every segment of `town` with `config`'s auto-pilot.
pub fn score(town: &Arc<Town>, config: &WorldConfig) -> Result<TownScore, SimError> {
    let (mut completed, mut frames, mut above, mut jumps) = (0, 0usize, 0usize, 0usize);
    let (mut turn_cmds, mut steps) = (Vec::new(), Vec::new());
    let mut max_route_distance = 0.0f32;
    for i in 0..town.segments.len() {
        let mut cmds = Vec::new();
        let r = drive_segment(Arc::clone(town), i, config, |o| cmds.push(o.state.steer))?;
        completed += usize::from(r.completed());
        max_route_distance = max_route_distance.max(r.max_route_distance);
        frames += cmds.len();
        above += cmds.iter().filter(|c| c.abs() > 0.9).count();
        jumps += cmds.windows(2).filter(|w| (w[1] - w[0]).abs() > 0.1).count();
        if town.segments[i].kind != SegmentKind::Straight {
            steps.extend(cmds.windows(2).map(|w| f64::from((w[1] - w[0]).abs())));
            turn_cmds.extend(cmds);
        }
    }
    let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
    Ok(TownScore {
        town: town.name.clone(),
        segments: town.segments.len(),
        completed,
        frames,
        turns: SteeringStats::of(&turn_cmds),
        above_0_9: above as f64 / frames.max(1) as f64,
        turn_step: mean(&steps),
        jumps_per_100: 100.0 * jumps as f64 / frames.max(1) as f64,
        max_route_distance,
    })
}

/// Scores every candidate on every town, on `jobs` worker threads; row i
/// holds candidate i's score per town, in the order of `towns`.
pub fn score_all(towns: &[Arc<Town>], candidates: &[Candidate], jobs: usize) -> Result<Vec<Vec<TownScore>>, SimError> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    /// One candidate's scores, once a worker has driven it.
    type Slot = Option<Result<Vec<TownScore>, SimError>>;
    let results: std::sync::Mutex<Vec<Slot>> = std::sync::Mutex::new((0..candidates.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(c) = candidates.get(i) else { break };
                let world = c.world();
                let row = towns.iter().map(|t| score(t, &world)).collect::<Result<Vec<_>, _>>();
                if let Ok(mut r) = results.lock() {
                    r[i] = Some(row);
                }
            });
        }
    });
    results.into_inner().unwrap_or_default().into_iter().flatten().collect()
}

/// The objective: every segment of every training town completed, no
/// more than `max_above_0_9` of the frames above 0.9, never more than
/// `max_route_distance` from the route; among those, the candidates whose
/// mean frame-to-frame change inside turns (summed over the towns) is
/// within `smooth_slack` of the smoothest, and of them the one that keeps
/// closest to the route (its largest distance over the towns). The second
/// step is there because smoothness alone can prefer the laziest
/// controller: through junctions (`+junctions`) the smoothest of the grid
/// cut town1's turns by 0.6 m, while ones within 10 % of its smoothness
/// stayed within 0.2 m (docs/sim.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objective {
    pub max_above_0_9: f64,
    pub max_route_distance: f32,
    pub smooth_slack: f64,
}

impl Default for Objective {
    fn default() -> Self {
        Self { max_above_0_9: 0.005, max_route_distance: 1.0, smooth_slack: 0.1 }
    }
}

impl Objective {
    /// Whether a candidate's scores meet every bound.
    pub fn admits(&self, scores: &[TownScore]) -> bool {
        scores.iter().all(|s| s.completed == s.segments && s.above_0_9 <= self.max_above_0_9 && s.max_route_distance <= self.max_route_distance)
    }

    /// The smoothness figure: mean frame-to-frame change in turns, summed over the towns.
    pub fn cost(&self, scores: &[TownScore]) -> f64 {
        scores.iter().map(|s| s.turn_step).sum()
    }

    fn tracking(scores: &[TownScore]) -> f32 {
        scores.iter().map(|s| s.max_route_distance).fold(0.0, f32::max)
    }

    /// Index of the chosen row (`rows[i]` holds one score per town), if any is admitted.
    pub fn choose(&self, rows: &[Vec<TownScore>]) -> Option<usize> {
        let admitted: Vec<usize> = (0..rows.len()).filter(|&i| self.admits(&rows[i])).collect();
        let best = admitted.iter().map(|&i| self.cost(&rows[i])).min_by(f64::total_cmp)?;
        admitted
            .into_iter()
            .filter(|&i| self.cost(&rows[i]) <= best * (1.0 + self.smooth_slack))
            .min_by(|&a, &b| Self::tracking(&rows[a]).total_cmp(&Self::tracking(&rows[b])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(completed: usize, above: f64, step: f64) -> Vec<TownScore> {
        row_at(completed, above, step, 0.5)
    }

    fn row_at(completed: usize, above: f64, step: f64, distance: f32) -> Vec<TownScore> {
        vec![TownScore {
            town: "t".into(),
            segments: 10,
            completed,
            frames: 100,
            turns: SteeringStats::default(),
            above_0_9: above,
            turn_step: step,
            jumps_per_100: 0.0,
            max_route_distance: distance,
        }]
    }

    #[test]
    fn the_smoothest_admitted_row_is_chosen() {
        let rows = vec![row(9, 0.0, 0.001), row(10, 0.02, 0.002), row(10, 0.0, 0.010), row(10, 0.001, 0.004)];
        assert_eq!(Objective::default().choose(&rows), Some(3));
        assert_eq!(Objective::default().choose(&rows[..2]), None);
    }

    #[test]
    fn among_the_smooth_ones_the_closest_to_the_route_is_chosen() {
        let rows = vec![row_at(10, 0.0, 0.0020, 0.6), row_at(10, 0.0, 0.0021, 0.2), row_at(10, 0.0, 0.0030, 0.05)];
        assert_eq!(Objective::default().choose(&rows), Some(1));
    }

    #[test]
    fn the_grid_holds_carla_and_the_default() {
        let g = grid();
        assert_eq!(g.len(), 100);
        let carla = crate::world::Autopilot::Carla098.world();
        assert!(g.iter().any(|c| c.planner == carla.planner && c.lookahead_m == carla.lookahead_m && c.lateral == carla.lateral));
        let tuned = WorldConfig::default();
        assert!(g.iter().any(|c| c.planner == tuned.planner && c.lookahead_m == tuned.lookahead_m && c.lateral == tuned.lateral));
    }
}
