//! `viewer-proc`: the teach window (docs/teach.md). A node of the run that
//! reads the camera frames and the learner's controls from shared memory
//! and publishes the person's wheel and keys; the supervisor never waits
//! for it, so a slow, stopped or closed window costs the pipeline nothing.

use std::num::NonZeroU32;
use std::rc::Rc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use shm_schemas::{source, CameraFrame, Control, Endpoint, Hands, RunIdentity, Sender, Services, Wheel};
use viewer::screen::{Counters, FrameView};
use viewer::strip::Steering;
use viewer::{Action, Controls, Driver, Key, Screen};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

#[derive(Parser)]
#[command(name = "viewer-proc", version, about = "The teach window: watches a run and publishes a person's wheel and keys")]
struct Args {
    #[arg(long, default_value = "town1", help = sim::town::TOWN_HELP)]
    town: String,
    /// Who drives first: person, model or autopilot; watch: nobody, the run's strategy decides.
    #[arg(long, default_value = "person", value_parser = parse_driver)]
    driver: Driver,
    /// Start paused (F2 resumes).
    #[arg(long)]
    paused: bool,
    /// Speak this schema version instead of the built one (tests of the schema check).
    #[arg(long, hide = true)]
    schema_version: Option<u32>,
}

fn parse_driver(s: &str) -> Result<Driver, String> {
    Driver::parse(s).ok_or_else(|| format!("unknown driver {s:?}; valid: person, model, autopilot, watch"))
}

/// How often the wheel is published even when nothing changed.
const WHEEL_EVERY: Duration = Duration::from_millis(50);
/// The shortest time between two pictures: at most 25 a second, so the
/// window draws at the pipeline's 20 Hz and never more.
const MIN_DRAW_INTERVAL: Duration = Duration::from_millis(40);
/// How long the window stays after Esc for the supervisor to stop it.
const QUIT_GRACE: Duration = Duration::from_secs(10);

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    shm_schemas::logging::init("info");
    shm_schemas::logging::exit_on_error("viewer-proc", run(args))
}

fn run(args: Args) -> anyhow::Result<()> {
    if std::env::var_os("DISPLAY").is_none() {
        bail!(
            "no display: DISPLAY is unset{}; the teach window needs an X server. Without a desktop, run it under Xvfb: \
             xvfb-run -a -s \"-screen 0 1280x800x24\" supervisor teach ... (Debian: apt-get install xvfb)",
            if std::env::var_os("WAYLAND_DISPLAY").is_some() { " (Wayland without XWayland is not supported)" } else { " and so is WAYLAND_DISPLAY" }
        );
    }
    let town = sim::town::Town::from_spec(&args.town).context("the town to draw")?;
    let run = RunIdentity::from_env()?;
    let version = args.schema_version.unwrap_or(shm_schemas::SCHEMA_VERSION);
    let endpoint = Endpoint::new(&run, &format!("viewer-proc-{}", std::process::id()), version)?;
    let bus = Bus {
        frames: endpoint.receiver(&Services::FRAME)?,
        controls: endpoint.receiver(&Services::CONTROL)?,
        wheel: endpoint.sender(&Services::WHEEL)?,
        endpoint,
    };
    let mut controls = Controls::new(args.driver);
    controls.paused = args.paused;
    let mut app = App {
        bus,
        screen: Screen::new(town),
        controls,
        counters: Counters::default(),
        title: format!("qhebb teach - {}", args.town),
        window: None,
        seq: 0,
        last_wheel: None,
        last_tick: Instant::now(),
        last_draw: None,
        dirty: true,
        rates: Rates::default(),
        quit_at: None,
        error: None,
    };
    let event_loop = EventLoop::new().context("opening the display")?;
    event_loop.run_app(&mut app).context("the window's event loop")?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct Bus {
    frames: shm_schemas::Receiver<CameraFrame>,
    controls: shm_schemas::Receiver<Control>,
    wheel: Sender<Wheel>,
    // Last: the ports above go before their node.
    endpoint: Endpoint,
}

struct Surface {
    window: Rc<Window>,
    surface: softbuffer::Surface<Rc<Window>, Rc<Window>>,
    /// The buffer's size (resized when the window's changes).
    size: (NonZeroU32, NonZeroU32),
}

/// The window's colour outside the picture (0RGB).
const BACKGROUND: u32 = 0x000c_0d10;

/// Frames per second over the last second.
#[derive(Default)]
struct Rates {
    controls: std::collections::VecDeque<Instant>,
    draws: std::collections::VecDeque<Instant>,
}

fn per_second(q: &mut std::collections::VecDeque<Instant>, now: Instant) -> f32 {
    while q.front().is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1)) {
        q.pop_front();
    }
    q.len() as f32
}

struct App {
    bus: Bus,
    screen: Screen,
    controls: Controls,
    counters: Counters,
    title: String,
    window: Option<Surface>,
    seq: u64,
    last_wheel: Option<(Instant, Hands, u32, [u32; Action::ALL.len()])>,
    last_tick: Instant,
    last_draw: Option<Instant>,
    dirty: bool,
    rates: Rates,
    quit_at: Option<Instant>,
    error: Option<anyhow::Error>,
}

fn key_of(code: KeyCode) -> Option<Key> {
    Some(match code {
        KeyCode::ArrowLeft | KeyCode::KeyA => Key::Left,
        KeyCode::ArrowRight | KeyCode::KeyD => Key::Right,
        KeyCode::Space => Key::Space,
        KeyCode::KeyT => Key::T,
        KeyCode::KeyN => Key::N,
        KeyCode::KeyP => Key::P,
        KeyCode::KeyR => Key::R,
        KeyCode::KeyW => Key::W,
        KeyCode::KeyS => Key::S,
        KeyCode::F1 => Key::F1,
        KeyCode::F2 | KeyCode::Pause => Key::Pause,
        KeyCode::Escape => Key::Escape,
        _ => return None,
    })
}

/// The viewer's press counts in the order of the `Wheel` message.
fn wire_presses(p: &[u32; Action::ALL.len()]) -> [u32; shm_schemas::action::COUNT] {
    use shm_schemas::action;
    let mut w = [0; action::COUNT];
    for a in Action::ALL {
        let i = match a {
            Action::Next => action::NEXT,
            Action::Previous => action::PREVIOUS,
            Action::Restart => action::RESTART,
            Action::Save => action::SAVE,
            Action::Quit => action::QUIT,
            Action::Pause => action::PAUSE,
        };
        w[i] = p[a as usize];
    }
    w
}

fn driven_by(mode: u32) -> Option<Driver> {
    match mode {
        0 => Some(Driver::Autopilot),
        1 | 2 => Some(Driver::Model),
        3 => Some(Driver::Person),
        _ => None,
    }
}

fn ended(events: u32) -> Option<&'static str> {
    use shm_schemas::event;
    event::ending(events).map(|bit| match bit {
        event::COLLISION => "collision",
        event::OFF_ROAD => "off the road",
        event::TIMEOUT => "timed out",
        _ => "completed",
    })
}

impl App {
    fn publish_wheel(&mut self) -> anyhow::Result<()> {
        let hands = Hands { steer: self.controls.wheel.steer(), touched: u32::from(self.controls.wheel.touched()), driver: self.controls.driver.code() };
        let now = Instant::now();
        let same = self
            .last_wheel
            .is_some_and(|(at, h, w, p)| h == hands && w == self.controls.weather && p == self.controls.presses && now.duration_since(at) < WHEEL_EVERY);
        if same {
            return Ok(());
        }
        let mut w = Wheel::new(self.bus.endpoint.version(), self.bus.endpoint.run().run_id);
        self.seq += 1;
        w.header.frame_id = self.seq;
        w.hands = hands;
        w.weather = self.controls.weather;
        w.presses = wire_presses(&self.controls.presses);
        self.bus.wheel.send_value(w)?;
        self.last_wheel = Some((now, hands, self.controls.weather, self.controls.presses));
        Ok(())
    }

    /// Reads what arrived: every control updates the picture of the run, the latest frame the camera.
    fn intake(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let mut latest = None;
        while let Some(f) = self.bus.frames.receive()? {
            if let Ok(f) = f {
                latest = Some(f);
            }
        }
        if let Some(f) = latest {
            self.screen.show_camera(&f.pixels);
            self.dirty = true;
        }
        while let Some(c) = self.bus.controls.receive()? {
            let Ok(c) = c else { continue };
            let i = &c.info;
            self.counters.trained += u64::from(c.trained);
            self.counters.misses += u64::from(i.applied_source == source::FALLBACK_AUTOPILOT);
            self.rates.controls.push_back(now);
            self.screen.observe(FrameView {
                frame_id: c.header.frame_id,
                segment: i.segment,
                segment_start: i.events & shm_schemas::event::SEGMENT_START != 0,
                pos: [i.state.x, i.state.y],
                heading: i.state.heading,
                speed: i.state.speed,
                weather: i.weather,
                steering: Steering { person: i.hands.steer, autopilot: i.autopilot, model: (c.has_prediction != 0).then_some(c.predicted), applied: c.applied },
                driven_by: driven_by(c.mode),
                ended: ended(i.events),
            });
            self.dirty = true;
        }
        self.counters.pipeline_hz = per_second(&mut self.rates.controls, now);
        Ok(())
    }

    fn redraw(&mut self) -> anyhow::Result<()> {
        let Some(s) = &mut self.window else { return Ok(()) };
        let now = Instant::now();
        self.last_draw = Some(now);
        self.rates.draws.push_back(now);
        self.counters.window_fps = per_second(&mut self.rates.draws, now);
        let picture = self.screen.draw(&self.controls, &self.counters);
        let size = s.window.inner_size();
        let (Some(w), Some(h)) = (NonZeroU32::new(size.width), NonZeroU32::new(size.height)) else { return Ok(()) };
        if s.size != (w, h) {
            s.surface.resize(w, h).map_err(|e| anyhow::anyhow!("resizing the window's buffer: {e}"))?;
            s.size = (w, h);
        }
        let mut buffer = s.surface.buffer_mut().map_err(|e| anyhow::anyhow!("the window's buffer: {e}"))?;
        let (pw, w) = (picture.width() as usize, w.get() as usize);
        buffer.fill(BACKGROUND);
        // Row by row: the picture's rows into the window's (clipped either way).
        for (row, src) in buffer.chunks_exact_mut(w).zip(picture.pixels().chunks_exact(pw * 3)) {
            for (out, p) in row.iter_mut().zip(src.chunks_exact(3)) {
                *out = (u32::from(p[0]) << 16) | (u32::from(p[1]) << 8) | u32::from(p[2]);
            }
        }
        buffer.present().map_err(|e| anyhow::anyhow!("presenting the window: {e}"))?;
        self.dirty = false;
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn quit(&mut self) {
        if self.quit_at.is_none() {
            self.controls.key(Key::Escape, true, 0);
            self.quit_at = Some(Instant::now());
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let l = self.screen.layout;
        let attrs = Window::default_attributes().with_title(self.title.clone()).with_inner_size(PhysicalSize::new(l.width, l.height)).with_resizable(false);
        let made = (|| -> anyhow::Result<Surface> {
            let window = Rc::new(event_loop.create_window(attrs).context("creating the window")?);
            let context = softbuffer::Context::new(window.clone()).map_err(|e| anyhow::anyhow!("softbuffer context: {e}"))?;
            let surface = softbuffer::Surface::new(&context, window.clone()).map_err(|e| anyhow::anyhow!("softbuffer surface: {e}"))?;
            let one = NonZeroU32::MIN;
            Ok(Surface { window, surface, size: (one, one) })
        })();
        match made {
            Ok(s) => {
                tracing::info!(title = %self.title, "window open");
                self.window = Some(s);
                // The supervisor waits for this first sample before it drives: the
                // viewer is subscribed (no frame goes unseen) and done setting up.
                if let Err(e) = self.publish_wheel() {
                    self.fail(event_loop, e);
                }
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => self.quit(),
            WindowEvent::Focused(false) => {
                // Keys released elsewhere never reach us: let go of the wheel.
                self.controls.key(Key::Left, false, 0);
                self.controls.key(Key::Right, false, 0);
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else { return };
                let Some(key) = key_of(code) else { return };
                let down = event.state == ElementState::Pressed;
                if event.repeat && !matches!(key, Key::Left | Key::Right) {
                    return;
                }
                if key == Key::Escape && down {
                    self.quit();
                } else {
                    let shown = self.screen.weather();
                    self.controls.key(key, down, shown);
                }
                self.dirty = true;
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        // SIGINT/SIGTERM (the supervisor stopping the run) end the window.
        if self.bus.endpoint.node().wait(Duration::ZERO).is_err() || self.quit_at.is_some_and(|t| now.duration_since(t) > QUIT_GRACE) {
            event_loop.exit();
            return;
        }
        let dt = now.duration_since(self.last_tick).as_secs_f32();
        self.last_tick = now;
        let before = self.controls.wheel.steer();
        self.controls.wheel.update(dt);
        let result = self.intake().and_then(|()| self.publish_wheel());
        if let Err(e) = result {
            self.fail(event_loop, e);
            return;
        }
        self.dirty |= before != self.controls.wheel.steer();
        let due = self.last_draw.is_none_or(|t| now.duration_since(t) >= MIN_DRAW_INTERVAL);
        if self.dirty && due {
            if let Some(s) = &self.window {
                s.window.request_redraw();
            }
        }
        event_loop.set_control_flow(ControlFlow::WaitUntil(now + Duration::from_millis(10)));
    }
}
