//! README's commands run as written: every `cargo run -p PACKAGE` in it
//! names a workspace package whose binary cargo can pick on its own (one
//! binary, or `default-run`). The supervisor grew a second binary
//! (replay-source) once and the main command stopped working unnoticed,
//! since CI runs only the test command.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn manifest(dir: &Path) -> toml::Table {
    let path = dir.join("Cargo.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.parse().unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The package directory of workspace member `name`.
fn member_dir(name: &str) -> PathBuf {
    let ws = manifest(&root());
    let members = ws["workspace"]["members"].as_array().expect("workspace members");
    members
        .iter()
        .filter_map(|m| m.as_str())
        .map(|m| root().join(m))
        .find(|dir| manifest(dir)["package"]["name"].as_str() == Some(name))
        .unwrap_or_else(|| panic!("README runs package {name}, which is not a workspace member"))
}

/// The binary names cargo would see for the package in `dir`.
fn binaries(dir: &Path, package: &str) -> Vec<String> {
    let mut bins = Vec::new();
    if dir.join("src/main.rs").exists() {
        bins.push(package.to_string());
    }
    if let Ok(entries) = std::fs::read_dir(dir.join("src/bin")) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "rs") {
                bins.extend(p.file_stem().and_then(|s| s.to_str()).map(str::to_string));
            } else if p.join("main.rs").exists() {
                bins.extend(p.file_name().and_then(|s| s.to_str()).map(str::to_string));
            }
        }
    }
    if let Some(explicit) = manifest(dir).get("bin").and_then(|b| b.as_array()) {
        bins.extend(explicit.iter().filter_map(|b| b.get("name")?.as_str().map(str::to_string)));
    }
    bins.sort();
    bins.dedup();
    bins
}

#[test]
fn every_cargo_run_in_readme_names_one_binary() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let mut checked = 0;
    for line in readme.lines().filter(|l| l.contains("cargo run")) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(i) = words.iter().position(|w| *w == "-p") else { continue };
        let package = words.get(i + 1).expect("a package after -p");
        if words.contains(&"--bin") {
            continue;
        }
        let dir = member_dir(package);
        let bins = binaries(&dir, package);
        let default_run = manifest(&dir)["package"].get("default-run").and_then(|d| d.as_str()).map(str::to_string);
        assert!(
            bins.len() == 1 || default_run.as_ref().is_some_and(|d| bins.contains(d)),
            "README runs `cargo run -p {package}`, but {package} has binaries {bins:?} and no default-run among them"
        );
        checked += 1;
    }
    assert!(checked > 0, "README has no `cargo run -p` command to check");
}
