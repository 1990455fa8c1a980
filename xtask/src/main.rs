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
mod cache;
mod check;
mod cite;
mod config;
mod directive;
mod escape;
mod lock;
mod math;
mod outputs;
mod panics;
mod parallel;
mod pdf;
mod placeholders;
mod preprocess;
mod stages;
mod student;
mod watch;

use anyhow::{Context, Result, bail};
use book::BookDirs;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The heap of this binary: the system allocator, with the count of bytes in
/// use that `cargo xtask bench` reads for peak memory (counting starts only
/// when the bench measures).
#[global_allocator]
static ALLOCATOR: bench::CountingAllocator = bench::CountingAllocator;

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
    /// error nothing is written: the previous book stays as it was. One run
    /// at a time per book: a second run waits for the first (see --no-wait).
    /// Relative paths are taken from the directory the command runs in.
    /// With --watch it then serves the book and rebuilds it whenever an input changes.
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
    /// itself as `cargo run --release -p xtask -- bench`. Takes the time budget (`--budget`) once the release build is done.
    Bench(bench::BenchArgs),
    /// Simulate the Spinbot and write the data file the project ships.
    SimulateSpinbot {
        /// Where to write the data file [default: data/spinbotdata.txt in the workspace].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Samples to log (default: the experiment's own, 100); more make a
        /// long log of the same motion for the long-log runs of the appendix.
        #[arg(long)]
        samples: Option<usize>,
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
    /// The Spinbot data file for Problem 2.1 (12 rows × samples), for
    /// instance the course's own file [default: `[data] spinbot` of
    /// report.toml, else the project's simulated data/spinbotdata.txt].
    #[arg(long, value_name = "PATH")]
    pub spinbot_data: Option<PathBuf>,
    /// The book's directory, which must exist [default: book/ in the workspace].
    #[arg(long, value_name = "DIR")]
    pub book: Option<PathBuf>,
    /// The student's name on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub name: Option<String>,
    /// The student's surname on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub surname: Option<String>,
    /// The student's ID number on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    pub student_id: Option<String>,
    /// Also print the submission (book/build/report.pdf: title page and
    /// Problems 2.1 and 2.2) and the whole book (book/build/book.pdf) with
    /// headless Chromium. `[pdf] enabled = true` in report.toml does the same
    /// on every run.
    #[arg(long)]
    pub pdf: bool,
    /// How long one Chromium run may take, in seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = pdf::DEFAULT_TIMEOUT_SECONDS)]
    pub chromium_timeout: u64,
    /// Fail at once when another run is building the same book, instead of
    /// waiting for it.
    #[arg(long)]
    pub no_wait: bool,
    /// After building, serve the book at http://127.0.0.1:PORT/ and rebuild it
    /// whenever the library, the data, report.toml or the book's sources
    /// change; open pages reload, and show the error of a failed rebuild.
    #[arg(long)]
    pub watch: bool,
    /// Compute every stage, even those whose outputs an earlier run with
    /// the same code and inputs kept (in target/<profile>/rlbook-cache/, or
    /// in $RLBOOK_CACHE_DIR), and keep the new ones.
    #[arg(long)]
    pub recompute: bool,
    /// Neither load nor keep any stage's outputs (no option: the bench sets
    /// it, to time the computations alone).
    #[arg(skip)]
    pub cache_off: bool,
    /// The port of --watch.
    #[arg(long, default_value_t = 3000, requires = "watch")]
    pub port: u16,
}

fn main() {
    let cli = Cli::parse();
    if matches!(cli.command, Command::Report(_))
        && let Err(e) = book::handle_interrupts()
    {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
    let outcome = match cli.command {
        Command::Report(args) if args.watch => {
            workspace_root().and_then(|root| watch::run(&root, &args))
        }
        Command::Report(args) => workspace_root().and_then(|root| report(&root, &args)),
        Command::MdbookPreprocessor { supports } => mdbook_preprocessor(supports),
        Command::Bench(mut args) => workspace_root().and_then(|root| {
            // The bench runs in the workspace; an --out given relative to the
            // caller's directory must keep meaning that place.
            if let Some(out) = &mut args.out {
                *out = std::path::absolute(&*out)
                    .with_context(|| format!("resolving {}", out.display()))?;
            }
            std::env::set_current_dir(&root)
                .with_context(|| format!("entering {}", root.display()))?;
            bench::run(&args)
        }),
        Command::SimulateSpinbot { out, samples } => workspace_root().and_then(|root| {
            simulate_spinbot(
                &out.unwrap_or_else(|| root.join(stages::SHIPPED_SPINBOT_DATA)),
                samples,
            )
        }),
    };
    if let Err(e) = outcome {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// The workspace root: the nearest directory at or above the current
/// directory, else above this executable, with a `Cargo.toml` declaring a
/// `[workspace]` and an `xtask/` directory. Found at run time, so that a
/// copied or moved checkout works on itself.
fn workspace_root() -> Result<PathBuf> {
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

/// Times one stage and prints a line for it.
pub fn stage<T>(name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let start = Instant::now();
    let value = f().with_context(|| format!("stage `{name}` failed"))?;
    print_timing(name, start.elapsed());
    Ok(value)
}

/// The line a stage prints: its name and how long it took.
pub fn print_timing(name: &str, elapsed: std::time::Duration) {
    print_timing_with(name, elapsed, "");
}

/// The same line with a note after the time.
pub fn print_timing_with(name: &str, elapsed: std::time::Duration, note: &str) {
    let line = format!(
        "{name:>24}  {:>8.1} ms  {note}",
        elapsed.as_secs_f64() * 1e3
    );
    say(format_args!("{}", line.trim_end()));
}

/// Writes a line of the run's report to standard output. A closed output
/// (`cargo xtask report | head -1`) is no reason to stop the run, which
/// goes on and publishes the book: the line is dropped.
pub fn say(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

fn report(root: &Path, args: &ReportArgs) -> Result<()> {
    let start = Instant::now();
    let book_dir = match &args.book {
        Some(dir) => dir.clone(),
        None => root.join("book"),
    };
    if !book_dir.is_dir() {
        bail!(
            "the book directory {} does not exist (--book names an existing mdBook \
             directory, with book.toml)",
            book_dir.display()
        );
    }
    let dirs = BookDirs::new(&book_dir);
    let wait = if args.no_wait {
        lock::Wait::No
    } else {
        lock::Wait::Yes
    };
    let _lock = lock::BookLock::acquire(&dirs.root, wait)?;
    if book::recover_now(&dirs)? {
        eprintln!(
            "note: an earlier run on {} was interrupted; the book is the one published last, \
             and the run's leftovers are removed",
            dirs.root.display()
        );
    }
    let config = config::Config::from_file(&root.join(config::REPORT_TOML))?;
    let inputs = stages::Inputs::resolve(root, args, &config);
    let mut out = outputs::Outputs::default();
    stages::run_all(&inputs, &mut out)?;
    let (results, mut files) = out.into_parts()?;
    book::add_math_assets(&mut files);
    let pdf = (args.pdf || config.pdf.enabled).then(|| book::PdfJob {
        author: inputs.student.author(),
        timeout: std::time::Duration::from_secs(args.chromium_timeout),
    });
    let had_pdf = [pdf::SUBMISSION_PDF, pdf::BOOK_PDF]
        .iter()
        .any(|name| dirs.build().join(name).exists());
    let run = stage("book", || {
        book::write_and_build(&dirs, &files, results, pdf.as_ref())
    })?;
    if pdf.is_none() && had_pdf {
        say(format_args!(
            "{:>24}  removed {} and {}: a PDF would no longer match the book (pass --pdf, or set \
             `[pdf] enabled = true` in {})",
            "pdf",
            pdf::SUBMISSION_PDF,
            pdf::BOOK_PDF,
            config::REPORT_TOML
        ));
    }
    print_timing("total", start.elapsed());
    say(format_args!("{:>24}  {run}", "run"));
    // `build` is a link to the run's directory: the path to open goes through it.
    let root = std::fs::canonicalize(&dirs.root).unwrap_or_else(|_| dirs.root.clone());
    say(format_args!(
        "open {}",
        BookDirs::new(root).build().join("index.html").display()
    ));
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

/// Writes the simulated Spinbot data (the default configuration, fixed seed,
/// optionally another number of samples).
fn simulate_spinbot(out: &Path, samples: Option<usize>) -> Result<()> {
    let mut config = rlbook::spinbot::sim::SimConfig::default();
    if let Some(n) = samples {
        config.samples = n;
    }
    let text = rlbook::spinbot::sim::simulate(&config)?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    say(format_args!("wrote {}", out.display()));
    Ok(())
}
