//! `vision-proc`: GIST of image files and feature statistics (the IPC node
//! comes as another subcommand).

mod node;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use vision::feature_stats;
use vision::gist::{Gist, GistParams};
use vision::image_io::load_rgb;

#[derive(Parser)]
#[command(version, about = "Camera frame -> GIST descriptor -> perception")]
struct Cli {
    /// GIST parameters (TOML, fields of GistParams); defaults per docs/vision.md.
    #[arg(long, global = true)]
    params: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run as the pipeline's vision node (started by the supervisor).
    Serve(node::ServeArgs),
    /// Print the GIST descriptor of an image, one value per line.
    Gist {
        image: PathBuf,
        /// Print a JSON array instead.
        #[arg(long)]
        json: bool,
    },
    /// Per-feature min/max/mean/std over images and the suggested coding range.
    FeatureStats {
        /// The images (PNG), at least one.
        #[arg(required = true)]
        images: Vec<PathBuf>,
        /// Print the whole summary as JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> std::process::ExitCode {
    shm_schemas::logging::init("info");
    shm_schemas::logging::exit_on_error("vision-proc", run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    let params = match &cli.params {
        Some(path) => {
            let text = shm_schemas::input::read_config(path)?;
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
        }
        None => GistParams::default(),
    };
    match cli.command {
        Command::Serve(a) => {
            if let Err(e) = node::serve(&a, &params) {
                eprintln!("vision-proc: error: {e}");
                std::process::exit(e.exit_code());
            }
        }
        Command::Gist { image, json } => {
            let g = gist_of(&params, &image, &mut None)?;
            if json {
                println!("{}", serde_json::to_string(&g)?);
            } else {
                let mut text = String::with_capacity(g.len() * 12);
                for v in &g {
                    text.push_str(&format!("{v}\n"));
                }
                print!("{text}");
            }
        }
        Command::FeatureStats { images, json } => {
            let mut cache = None;
            let frames = images.iter().map(|p| gist_of(&params, p, &mut cache)).collect::<Result<Vec<_>>>()?;
            let s = feature_stats::summarise(&frames)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                println!("# feature min max mean std ({} frames)", s.frames);
                for (i, f) in s.per_feature.iter().enumerate() {
                    println!("{i} {:.6e} {:.6e} {:.6e} {:.6e}", f.min, f.max, f.mean, f.std);
                }
                println!(
                    "# suggested range (pooled {}th..{}th percentile): alpha {:.6e} beta {:.6e}",
                    feature_stats::LOW_QUANTILE * 100.0,
                    feature_stats::HIGH_QUANTILE * 100.0,
                    s.alpha,
                    s.beta
                );
            }
        }
    }
    Ok(())
}

/// GIST of one file, reusing the filter bank while the image size stays.
fn gist_of(params: &GistParams, path: &Path, cache: &mut Option<Gist>) -> Result<Vec<f32>> {
    let frame = load_rgb(path)?;
    let reuse = cache.as_ref().is_some_and(|g| g.rows() == frame.rows && g.cols() == frame.cols);
    if !reuse {
        *cache = Some(Gist::new(params, frame.rows, frame.cols).with_context(|| format!("{}", path.display()))?);
    }
    let gist = cache.as_mut().context("GIST plan")?;
    let mut out = vec![0f32; gist.n_features()];
    gist.compute_rgb(&frame.data, &mut out).with_context(|| format!("{}", path.display()))?;
    Ok(out)
}
