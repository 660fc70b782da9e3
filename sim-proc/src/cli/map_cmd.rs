//! `sim-proc map`: a town's bird's-eye PNG.

use std::path::PathBuf;

use super::CliError;
use sim::town::Town;

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    #[arg(long, help = sim::town::TOWN_HELP)]
    pub town: String,
    /// Output PNG path.
    #[arg(long, value_name = "FILE")]
    pub png: PathBuf,
}

pub fn run_map(args: &MapArgs) -> Result<(), CliError> {
    let town = Town::from_spec(&args.town)?;
    sim::map::write_map(&town, &args.png)?;
    println!("wrote {} ({} segments) to {}", town.name, town.segments.len(), args.png.display());
    // The numbers drawn on the map, spelled out: what a training set's
    // `TOWN@SEGMENTS` selection picks.
    for (i, seg) in town.segments.iter().enumerate() {
        println!("  segment {i}: {}", seg.summary(&town.roads));
    }
    if !town.junctions.is_empty() {
        // The figures docs/sim.md sets beside CARLA's Town01.
        let t = town.junctions.iter().filter(|j| j.arms.len() == 3).count();
        let mut lengths: Vec<f32> = town.roads.iter().map(|r| r.length()).collect();
        lengths.sort_by(f32::total_cmp);
        println!(
            "  {} junctions ({t} T, {} X); streets between junctions {:.0} to {:.0} m, median {:.0} m",
            town.junctions.len(),
            town.junctions.len() - t,
            lengths[0],
            lengths[lengths.len() - 1],
            lengths[lengths.len() / 2]
        );
    }
    Ok(())
}
