//! The command-line subcommands' arguments and bodies. `main.rs` only
//! parses and dispatches, so a new subcommand is one enum variant there
//! plus its module here.

mod drive_cmd;
mod map_cmd;
mod render_cmd;
mod tune_cmd;

pub use drive_cmd::{run_drive, DriveArgs};
pub use map_cmd::{run_map, MapArgs};
pub use render_cmd::{run_render, RenderArgs};
pub use tune_cmd::{run_tune, TuneArgs};

use std::path::{Path, PathBuf};

use sim::town::TownError;
use sim::world::{SimError, WorldConfig};

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Town(#[from] TownError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Raster(#[from] sim::raster::RasterError),
    #[error("cannot read config {path}: {source}")]
    ReadConfig { path: PathBuf, source: shm_schemas::input::ReadConfigError },
    #[error("bad config {path}: {source}")]
    ParseConfig { path: PathBuf, source: toml::de::Error },
    #[error("cannot write {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

/// Loads a TOML `WorldConfig` (missing fields default), or the defaults.
pub fn load_world_config(path: Option<&Path>) -> Result<WorldConfig, CliError> {
    let Some(path) = path else { return Ok(WorldConfig::default()) };
    let text = shm_schemas::input::read_config(path).map_err(|source| CliError::ReadConfig { path: path.to_path_buf(), source })?;
    toml::from_str(&text).map_err(|source| CliError::ParseConfig { path: path.to_path_buf(), source })
}
