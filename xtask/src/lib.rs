//! The report crate: runs every computation of the `rlbook` library and
//! builds the book from the results.
//!
//! [`report`] is a run of `cargo xtask report`: its stages, the outputs it
//! holds in memory, `report.toml`, and the watch that repeats it. [`book`]
//! turns those outputs into the book: the preprocessor and its directives,
//! the check of the built pages, the publish, the book's lock and the PDFs.
//! [`exhibits`] makes the figures and tables from the library's typed
//! results; the chapters hold every sentence. [`bench`] times the computations at growing sizes for the appendix on
//! how the cost grows. [`parallel`] spreads independent work over the cores, and `testing`
//! holds the helpers the tests share (with the `test-hooks` feature).
//! The binaries are thin: `xtask` parses the command line, `bench` installs
//! the counting allocator and runs the bench.

pub mod bench;
pub mod book;
pub mod exhibits;
pub mod parallel;
pub mod report;
#[cfg(feature = "test-hooks")]
pub mod testing;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The workspace root: the nearest directory at or above the current
/// directory, else above this executable, with a `Cargo.toml` declaring a
/// `[workspace]` and an `xtask/` directory. Found at run time, so that a
/// copied or moved checkout works on itself.
pub fn workspace_root() -> Result<PathBuf> {
    let is_root = |dir: &Path| {
        dir.join("xtask").is_dir()
            && std::fs::read_to_string(dir.join("Cargo.toml"))
                .is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]"))
    };
    let cwd = std::env::current_dir().context("reading the current directory")?;
    let exe = std::env::current_exe().context("locating this executable")?;
    for start in [cwd.as_path(), exe.as_path()] {
        if let Some(root) = start.ancestors().find(|d| is_root(d)) {
            return Ok(root.to_path_buf());
        }
    }
    bail!(
        "cannot find the rlbook workspace: no directory above {} or {} holds a Cargo.toml \
         with [workspace] and an xtask/ directory",
        cwd.display(),
        exe.display()
    )
}

/// Writes the simulated Spinbot data (the default configuration, fixed seed,
/// optionally another number of samples).
pub fn simulate_spinbot(out: &Path, samples: Option<usize>) -> Result<()> {
    let mut config = rlbook::spinbot::sim::SimConfig::default();
    if let Some(n) = samples {
        config.samples = n;
    }
    let text = rlbook::spinbot::sim::simulate(&config)?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    report::say(format_args!("wrote {}", out.display()));
    Ok(())
}
