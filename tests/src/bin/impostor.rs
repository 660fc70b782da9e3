//! A process that joins a run with the run's id and root (from the same
//! environment a child gets) but a key of its own, and publishes on every
//! topic a child does: frames as sim-proc, features as vision-proc,
//! controls and a "model saved" status as learner-proc, `--hz` times a
//! second until killed. The e2e tests start it beside a run: nothing it
//! sends may change the run.

use std::time::Duration;

use shm_schemas::key::RunKey;
use shm_schemas::run::{ENV_IOX_ROOT, ENV_RUN_ID};
use shm_schemas::{CameraFrame, Control, Endpoint, Features, Header, MessageKind, RunIdentity, Services, Stage, StageState, Status};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let hz: u64 = std::env::args().skip_while(|a| a != "--hz").nth(1).map_or(Ok(50), |v| v.parse())?;
    let id = u64::from_str_radix(&std::env::var(ENV_RUN_ID)?, 16)?;
    let run = RunIdentity { root: std::env::var(ENV_IOX_ROOT)?.into(), key: Some(RunKey::fresh()?), ..RunIdentity::with_id(id) };
    let ep = Endpoint::new(&run, &format!("impostor-{}", std::process::id()), shm_schemas::SCHEMA_VERSION)?;
    let frames = ep.sender::<CameraFrame>(&Services::FRAME)?;
    let features = ep.sender::<Features>(&Services::FEATURES)?;
    let controls = ep.sender::<Control>(&Services::CONTROL)?;
    let status = ep.sender::<Status>(&Services::STATUS)?;
    println!("impostor: publishing");
    for n in 0.. {
        let header = |kind| Header::new(ep.version(), kind, id, n);
        let mut f = frames.loan()?;
        f.msg().header = header(MessageKind::Frame);
        f.send()?;
        let mut g = features.loan()?;
        g.msg().header = header(MessageKind::Features);
        g.send()?;
        let mut c = controls.loan()?;
        c.msg().header = header(MessageKind::Control);
        c.msg().applied = 0.9;
        c.send()?;
        let mut s = Status::new(ep.version(), id, Stage::Learner, StageState::Running);
        shm_schemas::set_text(&mut s.text, "saved");
        status.send_value(s)?;
        std::thread::sleep(Duration::from_millis(1000 / hz.max(1)));
    }
    Ok(())
}
