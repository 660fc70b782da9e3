//! The learner-proc IPC node (`learner-proc serve`): for each features
//! message it predicts, lets the strategy choose the control and the
//! training decision, trains, and publishes the control (runtime.md).
//! Commands: save / load / reset the model, freeze (test mode).

use std::path::{Path, PathBuf};

use shm_schemas::clock::monotonic_ns;
use shm_schemas::node::{NodeError, NodeLink};
use shm_schemas::{driver, stamp, text, Command, CommandKind, Control, Features, MessageKind, Services, Stage, StageState};

use crate::die_at::{DieAt, Point};
use qhebb::durability::{Durable, Kind, Record, Seen};
use qhebb::learner::{FrameOutput, Learner, LearnerConfig};
use qhebb::model::QHebbModel;
use qhebb::strategy::{Driver, Person, StrategyConfig};

/// `learner-proc serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    #[arg(long, help = concat!("Exploration strategy (overrides the configuration's): ", qhebb::strategy_forms!(), "."))]
    pub strategy: Option<String>,
    /// Learner configuration (TOML).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from this saved model (e.g. the checkpoint of a previous incarnation).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Test mode from the start: the model drives (`u = p`) and nothing is trained.
    #[arg(long)]
    pub frozen: bool,
    /// Speak this schema version instead of the built one (tests of the schema check).
    #[arg(long, hide = true)]
    pub schema_version: Option<u32>,
    /// Write-ahead log and checkpoints here (durability.md); a restarted
    /// learner given the same directory recovers every acknowledged update.
    #[arg(long)]
    pub state_dir: Option<PathBuf>,
    /// Frames between checkpoints (each empties the log).
    #[arg(long, default_value_t = 200)]
    pub checkpoint_every: u64,
    /// Fault injection for tests: abort at FRAME@received|logged|published,... (once each).
    #[arg(long, hide = true, default_value = "")]
    pub die_at: DieAt,
}

fn err(e: impl std::error::Error + Send + Sync + 'static) -> NodeError {
    NodeError::stage(Stage::Learner, e)
}

/// The person at the wheel of a frame (teach), from its [`shm_schemas::Hands`].
fn person(h: &shm_schemas::Hands) -> Option<Person> {
    let driver = match h.driver {
        driver::PERSON => Driver::Person,
        driver::MODEL => Driver::Model,
        driver::AUTOPILOT => Driver::Autopilot,
        _ => return None,
    };
    Some(Person { steer: h.steer.clamp(-1.0, 1.0), touched: h.touched != 0, driver })
}

fn load_config(args: &ServeArgs) -> Result<LearnerConfig, NodeError> {
    let mut config = match &args.config {
        Some(p) => {
            let t = shm_schemas::input::read_config(p).map_err(err)?;
            LearnerConfig::from_toml(&t).map_err(err)?
        }
        None => LearnerConfig::default(),
    };
    if let Some(s) = &args.strategy {
        config.strategy = s.parse::<StrategyConfig>().map_err(err)?;
    }
    Ok(config)
}

fn build(config: &LearnerConfig, model: Option<&Path>) -> Result<Learner, NodeError> {
    let mut learner = match model {
        Some(p) => Learner::with_model(QHebbModel::load(p).map_err(err)?, config).map_err(err)?,
        None => Learner::from_config(config).map_err(err)?,
    };
    // Stamps that subtract from the other processes' stamps.
    learner.set_clock(monotonic_ns);
    Ok(learner)
}

/// Runs the node until a stop command or SIGINT/SIGTERM.
pub fn serve(args: &ServeArgs) -> Result<(), NodeError> {
    let config = load_config(args)?;
    let mut learner = build(&config, args.model.as_deref())?;
    if args.frozen {
        learner.freeze();
    }
    let link = NodeLink::join(Stage::Learner, args.schema_version)?;
    let mut durable = match &args.state_dir {
        Some(dir) => {
            let (d, l) = Durable::open(dir, link.endpoint.run().run_id, args.checkpoint_every, &config, learner).map_err(err)?;
            tracing::info!(dir = %dir.display(), recovery = ?d.recovery, "learner state recovered");
            learner = l;
            Some(d)
        }
        None => None,
    };
    let features = link.endpoint.receiver::<Features>(&Services::FEATURES)?;
    let controls = link.endpoint.sender::<Control>(&Services::CONTROL)?;
    let ws = link.endpoint.waitset()?;
    let _g = [link.attach(&ws, link.commands.listener())?, link.attach(&ws, features.listener())?];
    link.report(StageState::Ready, "")?;
    while link.next_turn(&ws, |cmd| on_command(&link, &mut learner, &mut durable, &config, cmd))? {
        features.drain_events();
        while let Some(f) = features.receive()? {
            let f = match f {
                Ok(f) => f,
                Err(r) => {
                    link.refused("vision-proc", r)?;
                    continue;
                }
            };
            let received = monotonic_ns();
            let id = f.header.frame_id;
            let die = |point| args.state_dir.as_deref().map(|d| args.die_at.check(d, id, point));
            die(Point::Received);
            let mut stamps = f.header.stamps;
            stamps[stamp::LEARNER_RECEIVED] = received;
            match durable.as_ref().map_or(Seen::New, |d| d.seen(id)) {
                Seen::New => {}
                Seen::Logged(out) => {
                    // Logged by a previous incarnation, maybe never acknowledged: acknowledge it now.
                    let label = learner.label(person(&f.info.hands), f.info.autopilot);
                    publish(&controls, &link, &f, stamps, &out, label)?;
                    continue;
                }
                Seen::Old => continue,
            }
            let kind = if learner.is_frozen() { Kind::Frozen } else { Kind::Training };
            let (out, label) = match learner.step_taught(&f.gist, f.info.autopilot, person(&f.info.hands)) {
                Ok(o) => o,
                Err(e) => {
                    // The learner refuses non-finite input itself; counted like a NaN message.
                    tracing::warn!("learner-proc rejected frame {id}: {e}");
                    let mut t = link.rejections.get();
                    t.nan += 1;
                    link.rejections.set(t);
                    if let Some(d) = &mut durable {
                        let rec = Record { frame_id: id, kind: Kind::Rejected, autopilot: f.info.autopilot, output: None, update: Vec::new() };
                        d.log(&rec).map_err(err)?;
                    }
                    continue;
                }
            };
            stamps[stamp::PREDICT_DONE] = learner.predicted_ns();
            stamps[stamp::TRAIN_DONE] = monotonic_ns();
            if let Some(d) = &mut durable {
                let update = if out.trained { learner.last_coded().to_vec() } else { Vec::new() };
                // The label is what a replay trains with (a person's steering when taught).
                d.log(&Record { frame_id: id, kind, autopilot: label, output: Some(out), update }).map_err(err)?;
                stamps[stamp::LOGGED] = monotonic_ns();
            }
            die(Point::Logged);
            publish(&controls, &link, &f, stamps, &out, label)?;
            link.count_processed();
            die(Point::Published);
            if let Some(d) = &mut durable {
                d.maybe_checkpoint(&learner).map_err(err)?;
            }
        }
    }
    let _ = link.report(StageState::Stopping, "");
    Ok(())
}

/// Publishes the control of features `f`: `out`, with the upstream `stamps`.
fn publish(
    controls: &shm_schemas::Sender<Control>,
    link: &NodeLink,
    f: &Features,
    stamps: [u64; stamp::COUNT],
    out: &FrameOutput,
    label: f32,
) -> Result<(), NodeError> {
    let mut header = link.header_after(MessageKind::Control, &f.header);
    header.stamps = stamps;
    let mut loan = controls.loan()?;
    let msg = loan.msg();
    *msg = Control {
        header,
        info: f.info,
        applied: out.applied,
        predicted: out.predicted.unwrap_or(0.0),
        certainty: out.certainty,
        has_prediction: out.predicted.is_some() as u32,
        label,
        mode: u32::from(out.mode.code()),
        trained: out.trained as u32,
    };
    msg.header.stamps[stamp::CONTROL_PUBLISHED] = monotonic_ns();
    loan.send()?;
    Ok(())
}

/// Applies one command. A model that cannot be written (a read-only
/// folder, a full disk) is said to the supervisor, and the learner and its
/// state go on; any other error ends the node.
fn on_command(link: &NodeLink, learner: &mut Learner, durable: &mut Option<Durable>, config: &LearnerConfig, cmd: &Command) -> Result<(), NodeError> {
    match command(learner, durable, config, cmd)? {
        Ok(()) => Ok(()),
        Err(e) => {
            tracing::error!("{e}");
            link.report(StageState::Running, &format!("{}{e}", shm_schemas::SAVE_FAILED))
        }
    }
}

/// `Ok(Err(_))`: the save command failed.
fn command(learner: &mut Learner, durable: &mut Option<Durable>, config: &LearnerConfig, cmd: &Command) -> Result<Result<(), qhebb::PersistError>, NodeError> {
    let path = PathBuf::from(text(&cmd.text));
    match CommandKind::from_u32(cmd.kind) {
        Some(CommandKind::SaveModel) => return Ok(learner.model().save(&path)),
        Some(CommandKind::LoadModel) => *learner = build(config, Some(&path))?,
        Some(CommandKind::ResetModel) => *learner = build(config, None)?,
        Some(CommandKind::SetLearning) if cmd.value == 0 => learner.freeze(),
        _ => return Ok(Ok(())),
    }
    // A rebuilt or frozen learner is checkpointed before the next frame.
    if let Some(d) = durable {
        d.rebuilt(learner).map_err(err)?;
    }
    Ok(Ok(()))
}
