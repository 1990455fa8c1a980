//! `cargo xtask`: runs every computation of the report and builds the book.
//!
//! `cargo xtask report` computes all results, writes figures, data and tables
//! into `book/src/generated/`, and renders the book into `book/build/`.
//! `cargo xtask bench` times the computations at growing sizes and writes
//! `bench/bench.json`, which the report's appendix reads.
//! `cargo xtask report --watch` serves the book and rebuilds it on every
//! change. `cargo xtask mdbook-preprocessor` is the same preprocessor for the
//! mdBook CLI (`mdbook build book`). See `--help` of each command.

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;
use xtask::book::{self, pdf, publish};
use xtask::report::{self, stages};
use xtask::{bench, workspace_root};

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
    /// Runs the `bench` binary optimized, as `cargo run --release -p xtask
    /// --bin bench -- ARGS` (the first release build takes a while), with
    /// these arguments; `cargo xtask bench --help` lists them.
    Bench {
        /// The bench's own arguments.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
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
struct ReportArgs {
    /// The Spinbot data file for Problem 2.1 (12 rows × samples), for
    /// instance the course's own file [default: `[data] spinbot` of
    /// report.toml, else the project's simulated data/spinbotdata.txt].
    #[arg(long, value_name = "PATH")]
    spinbot_data: Option<PathBuf>,
    /// The book's directory, which must exist [default: book/ in the workspace].
    #[arg(long, value_name = "DIR")]
    book: Option<PathBuf>,
    /// The student's name on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    name: Option<String>,
    /// The student's surname on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    surname: Option<String>,
    /// The student's ID number on the title page (default: `report.toml`, else blank).
    #[arg(long)]
    student_id: Option<String>,
    /// Also print the submission (book/build/report.pdf: title page and
    /// Problems 2.1 and 2.2) and the whole book (book/build/book.pdf) with
    /// headless Chromium (the CHROMIUM variable, else chromium,
    /// chromium-browser or google-chrome on the PATH). A PDF whose pages and
    /// info an earlier run printed is taken from the stages' cache (see
    /// --recompute), not printed again. `[pdf] enabled = true` in
    /// report.toml does the same on every run.
    #[arg(long)]
    pdf: bool,
    /// How long one Chromium run may take, in seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = pdf::DEFAULT_TIMEOUT_SECONDS)]
    chromium_timeout: u64,
    /// Fail at once when another run is building the same book, instead of
    /// waiting for it.
    #[arg(long)]
    no_wait: bool,
    /// After building, serve the book at http://127.0.0.1:PORT/ and rebuild it
    /// whenever the library, the data, report.toml or the book's sources
    /// change; open pages reload, and show the error of a failed rebuild.
    #[arg(long)]
    watch: bool,
    /// Compute every stage, even those whose outputs an earlier run with
    /// the same code and inputs kept (in target/<profile>/rlbook-cache/, or
    /// in $RLBOOK_CACHE_DIR), and keep the new ones; with --pdf, print the
    /// PDFs even when the cache holds them for the same pages and info.
    #[arg(long)]
    recompute: bool,
    /// The port of --watch.
    #[arg(long, default_value_t = 3000, requires = "watch")]
    port: u16,
}

impl ReportArgs {
    /// The run these options ask for.
    fn options(&self) -> report::Options {
        report::Options {
            spinbot_data: self.spinbot_data.clone(),
            book: self.book.clone(),
            name: self.name.clone(),
            surname: self.surname.clone(),
            student_id: self.student_id.clone(),
            pdf: self.pdf,
            chromium_timeout: self.chromium_timeout,
            no_wait: self.no_wait,
            recompute: self.recompute,
            cache_off: false,
        }
    }
}

fn main() {
    let cli = Cli::parse();
    if matches!(cli.command, Command::Report(_))
        && let Err(e) = publish::handle_interrupts()
    {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
    let outcome = match cli.command {
        Command::Report(args) if args.watch => {
            workspace_root().and_then(|root| report::watch::run(&root, &args.options(), args.port))
        }
        Command::Report(args) => {
            workspace_root().and_then(|root| report::run(&root, &args.options()))
        }
        Command::MdbookPreprocessor { supports } => book::run_as_mdbook_preprocessor(
            supports
                .as_ref()
                .map(|Supports::Supports { renderer }| renderer.as_str()),
        ),
        Command::Bench { args } => bench::run_optimized(&args),
        Command::SimulateSpinbot { out, samples } => workspace_root().and_then(|root| {
            xtask::simulate_spinbot(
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
