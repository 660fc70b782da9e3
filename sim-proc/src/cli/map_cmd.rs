//! `sim-proc map`: a town's bird's-eye PNG.

use std::path::PathBuf;

use super::CliError;
use crate::town::Town;

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Town spec: town1, town2, town4, town7, urban:SEED or rural:SEED.
    #[arg(long)]
    pub town: String,
    /// Output PNG path.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run_map(args: &MapArgs) -> Result<(), CliError> {
    let town = Town::from_spec(&args.town)?;
    crate::map::write_map(&town, &args.out)?;
    println!("wrote {} ({} segments) to {}", town.name, town.segments.len(), args.out.display());
    Ok(())
}
