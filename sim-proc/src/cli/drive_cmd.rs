//! `sim-proc drive`: the auto-pilot drives segments (physics only) and a
//! per-frame CSV is written.

use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::Arc;

use super::{load_world_config, CliError};
use sim::drive::{drive_segment, write_csv_row, SteeringStats, CSV_HEADER};
use sim::town::Town;

#[derive(Debug, clap::Args)]
pub struct DriveArgs {
    #[arg(long, help = sim::town::TOWN_HELP)]
    pub town: String,
    /// Output CSV path.
    #[arg(long, value_name = "FILE")]
    pub csv: PathBuf,
    /// Drive only this segment (default: all, in order).
    #[arg(long)]
    pub segment: Option<usize>,
    /// TOML file with a `WorldConfig` (gains, speed, limits).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Auto-pilot preset, applied over `--config`: tuned (the default) or
    /// carla-0.9.8 (the untuned LocalPlanner with its bursts).
    #[arg(long)]
    pub autopilot: Option<sim::world::Autopilot>,
}

pub fn run_drive(args: &DriveArgs) -> Result<(), CliError> {
    let mut config = load_world_config(args.config.as_deref())?;
    if let Some(a) = args.autopilot {
        a.apply(&mut config);
    }
    let town = Arc::new(Town::from_spec(&args.town)?);
    let segments: Vec<usize> = match args.segment {
        Some(i) => {
            town.segment(i)?;
            vec![i]
        }
        None => (0..town.segments.len()).collect(),
    };
    let write_err = |source| CliError::Write { path: args.csv.clone(), source };
    let file = std::fs::File::create(&args.csv).map_err(write_err)?;
    let mut csv = BufWriter::new(file);
    writeln!(csv, "{CSV_HEADER}").map_err(write_err)?;
    let mut completed = 0;
    // The auto-pilot's commands, split by segment kind (straights apart).
    let (mut turns, mut straights) = (Vec::new(), Vec::new());
    for &i in &segments {
        let mut io_err = None;
        let straight = town.segments[i].kind == sim::town::SegmentKind::Straight;
        let result = drive_segment(Arc::clone(&town), i, &config, |o| {
            if straight { &mut straights } else { &mut turns }.push(o.state.steer);
            if io_err.is_none() {
                io_err = write_csv_row(&mut csv, i, o).err();
            }
        })?;
        if let Some(e) = io_err {
            return Err(write_err(e));
        }
        let seg = &town.segments[i];
        let ends: Vec<&str> = result.end_events.iter().map(|e| e.name()).collect();
        println!(
            "segment {i} ({}, {:.0} m): {} after {:.1} s, max distance from route {:.2} m",
            seg.kind.name(),
            seg.length(),
            ends.join("+"),
            result.frames as f64 * f64::from(config.dt),
            result.max_route_distance
        );
        if result.completed() {
            completed += 1;
        }
    }
    csv.flush().map_err(write_err)?;
    println!("steering in turns and s-bends: {}", SteeringStats::of(&turns));
    println!("steering on straights: {}", SteeringStats::of(&straights));
    println!("completed {completed} of {} segments", segments.len());
    Ok(())
}
