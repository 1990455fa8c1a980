//! `cargo xtask`: runs every computation of the report and builds the book.
//!
//! `cargo xtask report` computes all results, writes figures, data and tables
//! into `book/src/generated/`, and renders the book into `book/build/`.
//! `cargo xtask bench` times the computations at growing sizes and writes
//! `bench/bench.json`, which the report's appendix reads.
//! `cargo xtask report --watch` serves the book and rebuilds it on every
//! change. `cargo xtask mdbook-preprocessor` is the same preprocessor for the
//! mdBook CLI (`mdbook build book`). See `--help` of each command.

mod bench;
mod book;
mod check;
mod cite;
mod math;
mod outputs;
mod pdf;
mod placeholders;
mod preprocess;
mod stages;
mod student;
mod watch;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    bin_name = "cargo xtask",
    about = "Builds the Robot Learning homework 2 report",
    version
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compute every result, write figures and tables into the book, and build it.
    ///
    /// On success the book is in book/build/ (index.html, print.html). On any
    /// error nothing is written: the previous book stays as it was. With
    /// --watch it then serves the book and rebuilds it whenever an input changes.
    Report(ReportArgs),
    /// The book's preprocessor, as the mdBook CLI runs it (declared in book/book.toml).
    ///
    /// Reads mdBook's JSON on standard input and writes the processed book to
    /// standard output; `supports RENDERER` answers whether it supports a renderer.
    MdbookPreprocessor {
        #[command(subcommand)]
        supports: Option<Supports>,
    },
    /// Time every stage at growing sizes and write bench/bench.json.
    ///
    /// Runs optimized: from a debug build (the `cargo xtask` alias) it re-runs
    /// itself as `cargo run --release -p xtask -- bench`. Takes under two minutes.
    Bench(bench::BenchArgs),
    /// Simulate the Spinbot and write the data file the project ships.
    SimulateSpinbot {
        /// Where to write the data file.
        #[arg(long, default_value = "data/spinbotdata.txt")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum Supports {
    /// Exit 0 if the preprocessor supports this renderer.
    Supports { renderer: String },
}

/// Options of `cargo xtask report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// The Spinbot data file for Problem 2.1 (12 rows × samples). The default
    /// is the project's simulated data; pass the course's own file to build
    /// the report on it.
    #[arg(long, value_name = "PATH", default_value = "data/spinbotdata.txt")]
    pub spinbot_data: PathBuf,
    /// The book's directory.
    #[arg(long, value_name = "DIR", default_value = "book")]
    pub book: PathBuf,
    /// The student's name on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub name: Option<String>,
    /// The student's surname on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub surname: Option<String>,
    /// The student's ID number on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub student_id: Option<String>,
    /// Also print the book to book/build/report.pdf with headless Chromium.
    #[arg(long)]
    pub pdf: bool,
    /// After building, serve the book at http://127.0.0.1:PORT/ and rebuild it
    /// whenever the library, the data, report.toml or the book's sources
    /// change; open pages reload, and show the error of a failed rebuild.
    #[arg(long)]
    pub watch: bool,
    /// The port of --watch.
    #[arg(long, default_value_t = 3000, requires = "watch")]
    pub port: u16,
}

fn main() {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Report(args) if args.watch => in_workspace().and_then(|()| watch::run(&args)),
        Command::Report(args) => in_workspace().and_then(|()| report(&args)),
        Command::MdbookPreprocessor { supports } => mdbook_preprocessor(supports),
        Command::Bench(args) => in_workspace().and_then(|()| bench::run(&args)),
        Command::SimulateSpinbot { out } => in_workspace().and_then(|()| simulate_spinbot(&out)),
    };
    if let Err(e) = outcome {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// Runs from the workspace root, so relative paths mean the same everywhere.
fn in_workspace() -> Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .context("xtask lives inside the workspace")?;
    std::env::set_current_dir(root).with_context(|| format!("entering {}", root.display()))
}

/// Times one stage and prints a line for it.
pub fn stage<T>(name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let start = Instant::now();
    let value = f().with_context(|| format!("stage `{name}` failed"))?;
    print_timing(name, start.elapsed());
    Ok(value)
}

/// The line a stage prints: its name and how long it took.
pub fn print_timing(name: &str, elapsed: std::time::Duration) {
    println!("{name:>24}  {:>8.1} ms", elapsed.as_secs_f64() * 1e3);
}

fn report(args: &ReportArgs) -> Result<()> {
    let start = Instant::now();
    let mut out = outputs::Outputs::default();
    stages::run_all(args, &mut out)?;
    let (results, mut files) = out.into_parts()?;
    book::add_math_assets(&mut files);
    let dirs = book::BookDirs::new(&args.book);
    let index = stage("book", || {
        book::write_and_build(&dirs, &files, results, args.pdf)
    })?;
    print_timing("total", start.elapsed());
    let open = |path: PathBuf| {
        println!(
            "open {}",
            std::fs::canonicalize(&path).unwrap_or(path).display()
        )
    };
    open(index);
    if args.pdf {
        open(dirs.build().join(book::PDF));
    }
    Ok(())
}

fn mdbook_preprocessor(supports: Option<Supports>) -> Result<()> {
    use mdbook_preprocessor::Preprocessor;
    let pre = preprocess::ReportPreprocessor::from_disk();
    if let Some(Supports::Supports { renderer }) = supports {
        if pre
            .supports_renderer(&renderer)
            .map_err(|e| anyhow::anyhow!("{e}"))?
        {
            return Ok(());
        }
        bail!("renderer `{renderer}` is not supported");
    }
    let (ctx, book) =
        mdbook_preprocessor::parse_input(std::io::stdin()).map_err(|e| anyhow::anyhow!("{e:#}"))?;
    let book = pre.run(&ctx, book).map_err(|e| anyhow::anyhow!("{e:#}"))?;
    serde_json::to_writer(std::io::stdout(), &book)?;
    Ok(())
}

/// Writes the simulated Spinbot data (the default configuration, fixed seed).
fn simulate_spinbot(out: &Path) -> Result<()> {
    let text = rlbook::spinbot_sim::simulate(&rlbook::spinbot_sim::SimConfig::default())?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}
