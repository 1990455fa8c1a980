//! Finds the stylesheet and Latin Modern fonts that `pulldown-latex` ships in
//! its crate, so the xtask can embed them and the book serves its own math
//! font (no CDN). Cargo tells us where the dependency's sources are.

use std::process::Command;

fn main() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let target = std::env::var("TARGET").expect("cargo sets TARGET");
    // Only this platform's packages. Not `--offline`: on a fresh machine
    // `cargo build` has fetched the build's packages but not the
    // dev-dependencies, which `cargo metadata` resolves too; it fetches just
    // those, from the registry the build already uses.
    let output = Command::new(cargo)
        .args(["metadata", "--format-version", "1"])
        .args(["--filter-platform", &target, "--manifest-path"])
        .arg(format!("{manifest}/Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        output.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&output.stdout).expect("metadata is JSON");
    let manifest_path = meta["packages"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|p| p["name"] == "pulldown-latex")
        .and_then(|p| p["manifest_path"].as_str())
        .expect("pulldown-latex is a dependency");
    let dir = std::path::Path::new(manifest_path)
        .parent()
        .expect("a manifest has a directory");
    println!("cargo:rustc-env=PULLDOWN_LATEX_DIR={}", dir.display());
    println!("cargo:rerun-if-changed=build.rs");
}
