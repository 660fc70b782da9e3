//! `supervisor teach`: a person at the wheel (docs/teach.md); the teach
//! loop itself is the lab's (`lab::teach`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::bail;
use lab::teach::{Taught, TeachSpec};

#[derive(clap::Args)]
pub struct TeachArgs {
    #[arg(long, default_value = "town1", help = sim::town::TOWN_HELP)]
    town: String,
    /// Who drives first: person, model (person-siphon: touch the wheel to correct it) or autopilot.
    #[arg(long, default_value = "person", value_parser = clap::builder::PossibleValuesParser::new(lab::teach::DRIVERS))]
    driver: String,
    /// Start paused on the first frame (F2 resumes).
    #[arg(long)]
    paused: bool,
    /// Weather of the frames until W changes it: clear, cloudy, wet, wet-cloudy, rain, sunset, fog.
    #[arg(long, default_value = "clear")]
    weather: String,
    /// Go on teaching this saved model (default: a fresh one).
    #[arg(long)]
    model: Option<PathBuf>,
    /// The folder of this teach run: model.qhebb, frames.csv (one row a
    /// frame), report.json, learner-state/, recording.mcap. docs/outputs.md.
    #[arg(long, default_value = "runs/teach", value_name = "DIR")]
    out: PathBuf,
    /// Replace an earlier teach run in --out.
    #[arg(long)]
    force: bool,
    /// Record the taught run in OUT/recording.mcap (camera, GIST, steering,
    /// state, pose and the person at the wheel on /person/steering);
    /// `supervisor replay OUT` reads it.
    #[arg(long)]
    record: bool,
    /// Stop after this many frames (default: when the person quits).
    #[arg(long)]
    frames: Option<u64>,
    /// Cycle period (ms); 50 = 20 Hz.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    period_ms: u64,
    /// Directory of the child binaries (default: next to this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    #[command(flatten)]
    live: crate::teach_cli::FoxgloveArg,
}

/// `--foxglove [ADDR]` of the real-time commands: drive, teach, profile.
#[derive(clap::Args, Debug, Clone)]
pub struct FoxgloveArg {
    /// Stream the run live to Foxglove (camera, steering, pose) on HOST:PORT (default 127.0.0.1:8765).
    #[arg(long, num_args = 0..=1, default_missing_value = "127.0.0.1:8765", value_name = "ADDR")]
    pub foxglove: Option<String>,
}

/// Where the viewer runs; `--viewer` on `drive` shares it.
pub fn check_display() -> anyhow::Result<()> {
    if std::env::var_os("DISPLAY").is_none() {
        bail!(
            "no display: DISPLAY and WAYLAND_DISPLAY are unset (the viewer needs an X server). \
             Without a desktop, run under Xvfb: xvfb-run -a -s \"-screen 0 1280x800x24\" supervisor teach ... \
             (Debian: apt-get install xvfb)"
        );
    }
    Ok(())
}

/// `supervisor teach`.
pub fn teach(a: &TeachArgs) -> anyhow::Result<ExitCode> {
    check_display()?;
    let spec = TeachSpec {
        town: a.town.clone(),
        driver: a.driver.clone(),
        paused: a.paused,
        weather: a.weather.clone(),
        model: a.model.clone(),
        out: a.out.clone(),
        force: a.force,
        record: a.record,
        frames: a.frames,
        period: Duration::from_millis(a.period_ms),
        bin_dir: a.bin_dir.clone(),
        foxglove: a.live.foxglove.clone(),
    };
    let Taught { report, model, recorded, interrupted } = lab::teach::teach(&spec)?;
    println!(
        "taught {} frames ({} trained), {} deadline misses; model {} (learner-proc inspect {})",
        report.frames_accounted,
        report.trained_frames,
        report.misses,
        model.display(),
        model.display()
    );
    if let Some(r) = recorded {
        println!("recorded {} frames ({} left out) to {}", r.frames, r.dropped, r.path.display());
    }
    Ok(if interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
}
