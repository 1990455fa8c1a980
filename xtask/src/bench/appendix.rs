//! What the report's appendix takes from the bench: the measurements of
//! [`BENCH_FILE`] read and analysed ([`read_report`]), and the figures and
//! tables drawn from them. The report's stage uses this module alone, never
//! the sweeps that measure.

use super::analyse::{self, BenchAnalysis};
#[cfg(doc)]
use super::file::BENCH_FILE;
use super::file::BenchFile;
use anyhow::{Context, Result};
use std::path::Path;

pub use super::render::{figures, measurement_table, report_stages_table, summary_table};

/// Reads [`BENCH_FILE`] (or another path) and fits the growth of every stage.
///
/// # Errors
/// The file exists but cannot be read, is not valid JSON of the expected
/// shape, names an unknown stage, or holds a non-positive size or time; the
/// message names the file. An absent file is no error: the report then
/// says that the bench has not been run.
pub fn read_report(path: &Path) -> Result<BenchAnalysis> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(analyse::not_run(path)),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let file: BenchFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is malformed (expected the output of `cargo xtask bench`)",
            path.display()
        )
    })?;
    analyse::analyse(&file).with_context(|| format!("in {}", path.display()))
}
