//! `supervisor teach`: a person at the wheel (docs/teach.md). The real
//! pipeline runs in real time with the `manual` strategy, the viewer window
//! (`viewer-proc`) is started beside it, and the person's keys move the
//! run: segments, pause, save, quit. The learner is the durable learner of
//! the experiments; the model is saved on S and on exit.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{bail, Context};
use runtime::{Flow, FrameRecord, Mode, Outcome, Pipeline, RunSpec, RuntimeError, ViewerSpec};
use shm_schemas::{action, Stage, Wheel};

#[derive(clap::Args)]
pub struct TeachArgs {
    /// Town: town1, town2, town4, town7, urban:SEED or rural:SEED.
    #[arg(long, default_value = "town1")]
    town: String,
    /// Who drives first: person, model (person-siphon: touch the wheel to correct it) or autopilot.
    #[arg(long, default_value = "person")]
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

/// What the person's keys asked since the last look.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Asked {
    save: bool,
    quit: bool,
    pause_toggles: u32,
    /// Segment moves: +1 next, -1 previous, 0 restart.
    segment: Option<i64>,
}

impl Asked {
    /// Adds what was asked later (the segment moves are acted on at once, in the drive).
    fn merge(&mut self, later: Asked) {
        self.save |= later.save;
        self.quit |= later.quit;
        self.pause_toggles += later.pause_toggles;
    }
}

/// The presses seen so far.
#[derive(Debug, Default)]
struct Presses([u32; action::COUNT]);

impl Presses {
    fn take(&mut self, w: &Wheel) -> Asked {
        let new = |i: usize| w.presses[i].saturating_sub(self.0[i]);
        let mut a = Asked { save: new(action::SAVE) > 0, quit: new(action::QUIT) > 0, pause_toggles: new(action::PAUSE), segment: None };
        let moves = i64::from(new(action::NEXT)) - i64::from(new(action::PREVIOUS));
        if moves != 0 {
            a.segment = Some(moves);
        } else if new(action::RESTART) > 0 || new(action::NEXT) > 0 {
            a.segment = Some(0);
        }
        self.0 = w.presses;
        a
    }
}

const JOURNAL_HEADER: &str = "frame,segment,driver,person,touched,autopilot,predicted,applied,label,trained,missed,x,y,heading,speed,weather";

fn journal_row(r: &FrameRecord) -> Option<String> {
    let info = r.info?;
    let (predicted, applied, label, trained, missed) = match r.outcome {
        Outcome::Controlled(c) => {
            let p = if c.has_prediction != 0 { c.predicted.to_string() } else { String::new() };
            (p, c.applied, c.label, c.trained, 0)
        }
        Outcome::Missed { .. } => (String::new(), info.autopilot, info.autopilot, 0, 1),
    };
    let driver = shm_schemas::driver::name(info.hands.driver);
    let s = info.state;
    Some(format!(
        "{},{},{driver},{},{},{},{predicted},{applied},{label},{trained},{missed},{},{},{},{},{}",
        r.frame_id, info.segment, info.hands.steer, info.hands.touched, info.autopilot, s.x, s.y, s.heading, s.speed, info.weather
    ))
}

pub fn teach(a: &TeachArgs) -> anyhow::Result<ExitCode> {
    check_display()?;
    viewer_driver(&a.driver)?;
    // Bad names are refused here, with the valid ones, before any process starts.
    a.weather.parse::<sim::render::Weather>()?;
    sim::town::Town::from_spec(&a.town)?;
    let model = a.out.join("model.qhebb");
    let _claim = lab::out_dir::claim(&a.out, lab::out_dir::RunKind::Teach, a.force)?;
    let state = a.out.join("learner-state");
    // What an earlier run left that this one might not write again.
    let _ = std::fs::remove_dir_all(&state);
    for f in ["report.json", lab::dataset::RECORDING] {
        let _ = std::fs::remove_file(a.out.join(f));
    }
    let mut spec = RunSpec {
        mode: Mode::Realtime,
        town: a.town.clone(),
        strategy: "manual".into(),
        period: Duration::from_millis(a.period_ms),
        bin_dir: a.bin_dir.clone(),
        viewer: Some(ViewerSpec { driver: a.driver.clone(), paused: a.paused }),
        foxglove: a.live.foxglove.clone(),
        ..RunSpec::default()
    };
    spec.child_args.entry(Stage::Sim).or_default().push(format!("--weather={}", a.weather));
    let learner = spec.child_args.entry(Stage::Learner).or_default();
    learner.push(format!("--state-dir={}", state.display()));
    if let Some(m) = &a.model {
        learner.push(format!("--model={}", m.display()));
    }
    let mut pipeline = Pipeline::start(spec).context("starting the pipeline")?;
    let run = pipeline.run();
    eprintln!("supervisor: teach run {:x}; iox2: {}", run.run_id, run.iox2_command());
    eprintln!("supervisor: viewer-proc pid {}", pipeline.viewer_pid().unwrap_or(0));
    let journal_path = a.out.join("frames.csv");
    let mut journal = std::io::BufWriter::new(std::fs::File::create(&journal_path).with_context(|| format!("creating {}", journal_path.display()))?);
    writeln!(journal, "{JOURNAL_HEADER}")?;
    let mut recorder = if a.record {
        let path = a.out.join(lab::dataset::RECORDING);
        Some(lab::dataset::teach_record::TeachRecorder::start(pipeline.run(), &a.town, &a.weather, &path)?)
    } else {
        None
    };
    let outcome = teach_loop(&mut pipeline, a, &model, &mut journal, recorder.as_mut());
    journal.flush().with_context(|| format!("writing {}", journal_path.display()))?;
    if let Err(e) = &outcome {
        eprintln!("supervisor: {e:#}");
    }
    // The model is saved however the run ended, but for a dead learner.
    let saved = pipeline.save_model(&model, Duration::from_secs(10));
    // The recording's tap leaves the run before the run's resources are removed.
    let recorded = recorder.map(|r| r.finish());
    let report = pipeline.finish();
    std::fs::write(a.out.join("report.json"), serde_json::to_string_pretty(&lab::provenance::stamped(&report)?)?)?;
    println!(
        "taught {} frames ({} trained), {} deadline misses; model {} (learner-proc inspect {0})",
        report.frames_accounted,
        report.trained_frames,
        report.misses,
        model.display()
    );
    if let Some(r) = recorded {
        let r = r.context("the recording")?;
        println!("recorded {} frames ({} left out) to {}", r.frames, r.dropped, r.path.display());
    }
    saved.with_context(|| format!("saving the model to {}", model.display()))?;
    match outcome {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.chain().any(|c| matches!(c.downcast_ref::<RuntimeError>(), Some(RuntimeError::Interrupted))) => Ok(ExitCode::from(130)),
        Err(e) => Err(e),
    }
}

fn viewer_driver(name: &str) -> anyhow::Result<()> {
    match name {
        "person" | "model" | "autopilot" => Ok(()),
        _ => bail!("unknown --driver {name:?}; valid: person, model, autopilot"),
    }
}

/// Drives until the person quits (or `--frames`), pausing, saving and moving between segments as asked.
fn teach_loop(
    pipeline: &mut Pipeline,
    a: &TeachArgs,
    model: &Path,
    journal: &mut impl Write,
    mut recorder: Option<&mut lab::dataset::teach_record::TeachRecorder>,
) -> anyhow::Result<()> {
    let mut presses = Presses::default();
    let mut paused = a.paused;
    let limit = a.frames.unwrap_or(u64::MAX / 4);
    let segments = i64::from(pipeline.segments().max(1));
    let mut done = 0u64;
    // Paused from the start: the first frame is shown, then the car waits.
    let mut first = a.paused;
    // What the keys asked during the last drive, handled with what they ask now.
    let mut asked = Asked::default();
    loop {
        if pipeline.viewer_pid().is_none() {
            eprintln!("supervisor: the window is gone; saving and stopping");
            return Ok(());
        }
        if let Some(w) = pipeline.poll_wheel()? {
            asked.merge(presses.take(&w));
        }
        paused ^= asked.pause_toggles % 2 == 1;
        // Quitting saves the model anyway (teach, after the loop).
        if asked.quit {
            return Ok(());
        }
        if asked.save {
            pipeline.save_model(model, Duration::from_secs(10))?;
            eprintln!("supervisor: saved {}", model.display());
        }
        asked = Asked::default();
        if done >= limit {
            return Ok(());
        }
        if paused && !first {
            std::thread::sleep(Duration::from_millis(20));
            continue;
        }
        let mut journal_error = None;
        let mut record_error = None;
        let frames = if first { 1 } else { limit - done };
        first = false;
        pipeline.drive_on(frames, &mut |r: &FrameRecord| {
            done += 1;
            if let Some(row) = journal_row(r) {
                if let Err(e) = writeln!(journal, "{row}") {
                    journal_error.get_or_insert(e);
                }
            }
            if let (Some(rec), Outcome::Controlled(c)) = (recorder.as_deref_mut(), &r.outcome) {
                if let Err(e) = rec.frame(c) {
                    record_error.get_or_insert(e);
                }
            }
            // The window is gone: nobody is at the wheel.
            let Some(w) = &r.wheel else { return Flow::Stop };
            let now = presses.take(w);
            asked.merge(now);
            if asked.quit || asked.save || asked.pause_toggles > 0 {
                return Flow::Stop;
            }
            match now.segment {
                Some(m) => Flow::StartSegment((i64::from(r.segment) + m).rem_euclid(segments) as u32),
                None => Flow::Continue,
            }
        })?;
        if let Some(e) = journal_error {
            return Err(e).context("writing frames.csv");
        }
        if let Some(e) = record_error {
            return Err(e).context("recording");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presses_are_taken_once() {
        let mut p = Presses::default();
        let mut w = Wheel::new(1, 1);
        assert_eq!(p.take(&w), Asked::default());
        w.presses[action::NEXT] = 2;
        w.presses[action::SAVE] = 1;
        assert_eq!(p.take(&w), Asked { save: true, segment: Some(2), ..Asked::default() });
        assert_eq!(p.take(&w), Asked::default(), "the same counts again ask nothing");
        w.presses[action::RESTART] = 1;
        w.presses[action::PAUSE] = 3;
        assert_eq!(p.take(&w), Asked { pause_toggles: 3, segment: Some(0), ..Asked::default() });
    }
}
