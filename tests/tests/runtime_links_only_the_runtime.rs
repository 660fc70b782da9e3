//! README's claim about the layout, checked by cargo itself: the runtime
//! (supervision, deadlines, restarts, cleanup, latency) links no renderer,
//! physics engine, linear algebra of the learner, or recording format.

use std::path::Path;
use std::process::Command;

#[test]
fn runtime_links_only_the_runtime() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    let out = Command::new(cargo)
        .args(["tree", "--offline", "-p", "runtime", "-e", "normal,build", "--prefix", "none", "--manifest-path"])
        .arg(&manifest)
        .output()
        .expect("cargo tree");
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&out.stderr));
    assert!(tree.lines().any(|l| l.starts_with("iceoryx2 ")), "the tree lacks iceoryx2, so it is not the runtime's:\n{tree}");
    let crates: Vec<&str> = tree.lines().filter_map(|l| l.split_whitespace().next()).collect();
    for banned in ["wgpu", "naga", "rapier3d", "parry3d", "faer", "mcap", "zstd", "zstd-sys", "sim", "vision", "qhebb", "recording", "lab", "grids", "viewer"] {
        assert!(!crates.contains(&banned), "the runtime links {banned}:\n{tree}");
    }
}
