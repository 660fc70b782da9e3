//! A private X server for the tests that open a window (Xvfb), with the
//! tools that drive it as a person would (xdotool) and read it back
//! (ImageMagick's `import`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Whether a tool the window tests need is missing; says so (the test
/// then passes: CI installs them).
pub fn missing(test: &str) -> bool {
    let missing: Vec<&str> = ["Xvfb", "xdotool", "import"].into_iter().filter(|p| !found(p)).collect();
    if !missing.is_empty() {
        eprintln!("SKIPPED {test}: {missing:?} not installed (Debian: apt-get install xvfb xdotool imagemagick)");
    }
    !missing.is_empty()
}

fn found(program: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {program}")]).stdout(Stdio::null()).status().is_ok_and(|s| s.success())
}

pub struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    pub fn start() -> Self {
        let n = 40 + std::process::id() % 200;
        let display = format!(":{n}");
        // The X server works for the window, so it yields to the pipeline as the window does (nice 10).
        let child = Command::new("nice")
            .args(["-n", "10", "Xvfb", display.as_str(), "-screen", "0", "1280x800x24", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start Xvfb");
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
        let deadline = Instant::now() + Duration::from_secs(20);
        while !socket.exists() {
            assert!(Instant::now() < deadline, "Xvfb {display} did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self { child, display }
    }

    pub fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("DISPLAY", &self.display);
        c
    }

    pub fn xdotool(&self, args: &[&str]) -> String {
        let out = self.cmd("xdotool").args(args).output().expect("run xdotool");
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }

    pub fn screenshot(&self, window: &str, path: &Path) -> image::RgbImage {
        let ok = self.cmd("import").args(["-window", window]).arg(format!("png:{}", path.display())).status().expect("run import");
        assert!(ok.success(), "import failed");
        image::open(path).expect("read the screenshot").to_rgb8()
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
