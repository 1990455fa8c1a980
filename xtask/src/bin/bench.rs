//! The bench binary: times every computation at growing sizes and writes
//! `bench/bench.json` (see [`xtask::bench`]). It is its own binary so that
//! its global allocator, which counts the heap for the peak-memory figures,
//! is not the report's. `cargo xtask bench` runs it optimized.

use anyhow::{Context, Result};
use clap::Parser;
use std::path::PathBuf;
use xtask::bench::{self, CountingAllocator, DEFAULT_BUDGET};

/// The heap of the bench: the system allocator, with the count of bytes in
/// use that the peak-memory figures read (counting starts only when a
/// measurement does).
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Time every stage at growing sizes and write bench/bench.json.
#[derive(Parser)]
#[command(name = "cargo xtask bench", bin_name = "cargo xtask bench", version)]
struct Args {
    /// Where to write the measurements [default: bench/bench.json in the workspace].
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    /// Time budget of the whole run in seconds; sizes that would not fit are skipped.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_BUDGET)]
    budget: f64,
    /// Run unoptimized (`cargo xtask bench` then builds the bench without
    /// --release; timings are not representative).
    #[arg(long)]
    unoptimized: bool,
}

fn main() {
    let args = Args::parse();
    if let Err(e) = run(args) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<()> {
    if cfg!(debug_assertions) && !args.unoptimized {
        anyhow::bail!(
            "this bench binary is unoptimized: run `cargo xtask bench`, which builds it with \
             --release, or pass {}",
            bench::UNOPTIMIZED_FLAG
        );
    }
    let root = xtask::workspace_root()?;
    // The bench runs in the workspace; an --out given relative to the
    // caller's directory must keep meaning that place.
    let out = args
        .out
        .map(|out| {
            std::path::absolute(&out).with_context(|| format!("resolving {}", out.display()))
        })
        .transpose()?;
    std::env::set_current_dir(&root).with_context(|| format!("entering {}", root.display()))?;
    bench::run(&bench::Options {
        out,
        budget: args.budget,
    })
}
