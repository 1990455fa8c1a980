//! The report's computations, one stage per chapter.
//!
//! Each stage calls the library for one homework problem, puts its numbers
//! under its key of `results.json`, and adds its figures and tables.

use crate::ReportArgs;
use crate::outputs::Outputs;
use crate::stage;
use anyhow::Result;

/// Runs every stage in book order.
pub fn run_all(args: &ReportArgs, out: &mut Outputs) -> Result<()> {
    let _ = args;
    stage("meta", || {
        out.result(
            "meta",
            serde_json::json!({ "crate_version": env!("CARGO_PKG_VERSION") }),
        )
    })?;
    stage("demonstrations", || {
        out.result("imitation", rlbook::imitation::report())
    })?;
    Ok(())
}
