//! `cargo xtask report --pdf`: the whole book as one PDF, printed by headless Chromium.
//!
//! mdBook's `print.html` holds every chapter on one page with a page break
//! before each; the book's stylesheet keeps figures and equations whole.
//! Chromium prints it without headers or footers. Chromium runs with a fresh
//! profile and every background network feature off, so it loads nothing
//! but the book.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Names under which Chromium is commonly installed; `CHROMIUM` overrides.
const CANDIDATES: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

/// Finds a Chromium executable on the `PATH`.
pub fn find_chromium() -> Result<PathBuf> {
    if let Some(path) = std::env::var_os("CHROMIUM") {
        return Ok(PathBuf::from(path));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in CANDIDATES {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return Ok(candidate);
            }
        }
    }
    bail!(
        "--pdf needs Chromium, and none was found on the PATH (looked for {}). \
         Install it, e.g. on Debian or Ubuntu `sudo apt-get install chromium`, \
         or point the CHROMIUM variable at the executable.",
        CANDIDATES.join(", ")
    )
}

/// Prints `build/print.html` to `pdf`.
pub fn print(build: &Path, pdf: &Path) -> Result<()> {
    let chromium = find_chromium()?;
    let page = std::path::absolute(build.join("print.html"))?;
    let profile = std::env::temp_dir().join(format!("xtask-chromium-{}", std::process::id()));
    let pdf = std::path::absolute(pdf)?;
    let output = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-pdf-header-footer",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .with_context(|| format!("running {}", chromium.display()))?;
    let _ = std::fs::remove_dir_all(&profile);
    if !output.status.success() || !pdf.is_file() {
        bail!(
            "{} could not print {}:\n{}",
            chromium.display(),
            page.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    Ok(())
}
