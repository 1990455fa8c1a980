//! A report run: `cargo xtask report` computes every result and builds the
//! book from them, with its PDFs when asked.
//!
//! "Report" means this run and what it makes (the book in `BOOK/build/`, and
//! with `--pdf` the submission `report.pdf` and the whole `book.pdf`),
//! configured by `report.toml`. [`run`] checks the book, reads [`config`]
//! and the data file (both as [`input`]s), finds the browser if it is to
//! print, and only then takes the book's lock; it runs the [`stages`] into
//! [`outputs`] held in memory, and hands them to [`crate::book::publish`];
//! nothing is written before every stage has finished. [`watch`] repeats
//! the run on every change.

pub mod cache;
pub mod config;
pub mod console;
pub mod input;
pub mod outputs;
pub mod panics;
pub mod stages;
pub mod student;
pub mod watch;

use crate::book::{chromium, lock, pdf, publish};
use anyhow::{Context, Result, bail};
pub use console::{print_timing, print_timing_with, say};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a report run is asked to do: the options of `cargo xtask report`,
/// as the command line, the watch's rebuilds and the bench give them.
#[derive(Debug, Clone)]
pub struct Options {
    /// The Spinbot data file (relative paths: the caller's directory);
    /// `None`: `[data] spinbot` of `report.toml`, else the shipped file.
    pub spinbot_data: Option<PathBuf>,
    /// The book's directory; `None`: `book/` in the workspace.
    pub book: Option<PathBuf>,
    /// The student's name, overriding `report.toml`.
    pub name: Option<String>,
    /// The student's surname, overriding `report.toml`.
    pub surname: Option<String>,
    /// The student's ID number, overriding `report.toml`.
    pub student_id: Option<String>,
    /// Print the PDFs too.
    pub pdf: bool,
    /// How long one Chromium run may take, in seconds.
    pub chromium_timeout: u64,
    /// Fail at once when another run holds the book, instead of waiting.
    pub no_wait: bool,
    /// Compute every stage, even those an earlier run kept, and print the
    /// PDFs even when the cache has them from the same inputs.
    pub recompute: bool,
    /// Neither load nor keep any stage's outputs (the bench, which times
    /// the computations alone).
    pub cache_off: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            spinbot_data: None,
            book: None,
            name: None,
            surname: None,
            student_id: None,
            pdf: false,
            chromium_timeout: pdf::DEFAULT_TIMEOUT_SECONDS,
            no_wait: false,
            recompute: false,
            cache_off: false,
        }
    }
}

/// Times one stage and prints a line for it.
pub fn stage<T>(name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let start = Instant::now();
    let value = f().with_context(|| format!("stage `{name}` failed"))?;
    print_timing(name, start.elapsed());
    Ok(value)
}

/// Whether `dir` is a book this run can build: a directory with mdBook's
/// `book.toml` and the chapters' `src/SUMMARY.md`.
fn check_book(dir: &Path) -> Result<()> {
    let hint = "--book names an mdBook directory, with book.toml and src/SUMMARY.md";
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!(
                "the book directory {} does not exist ({hint})",
                dir.display()
            )
        }
        Err(e) => {
            Err(e).with_context(|| format!("cannot read the book directory {}", dir.display()))
        }
        Ok(m) if !m.is_dir() => bail!("the book {} is not a directory ({hint})", dir.display()),
        Ok(_) => {
            for needed in [publish::BOOK_TOML, publish::SUMMARY_MD] {
                if !dir.join(needed).is_file() {
                    bail!(
                        "{} is not a book: it has no {needed} ({hint})",
                        dir.display()
                    );
                }
            }
            Ok(())
        }
    }
}

/// Computes every result and publishes the book built from them, in the
/// workspace `root`.
pub fn run(root: &Path, args: &Options) -> Result<()> {
    let start = Instant::now();
    let book_dir = match &args.book {
        Some(dir) => dir.clone(),
        None => root.join("book"),
    };
    check_book(&book_dir)?;
    // Every input is read, and the browser found, before the lock is taken
    // and any stage runs: a run that cannot start or print computes nothing
    // and never keeps another one waiting.
    let config = config::Config::from_file(&root.join(config::REPORT_TOML))?;
    let inputs = stages::Inputs::resolve(root, args, &config);
    let spinbot = stages::read_spinbot_file(&inputs.spinbot_path)?;
    let job = if args.pdf || config.pdf.enabled {
        Some(publish::PdfJob {
            chromium: chromium::find()?,
            author: inputs.student.author(),
            timeout: std::time::Duration::from_secs(args.chromium_timeout),
            cache: inputs.cache,
        })
    } else {
        None
    };
    let dirs = publish::BookDirs::new(&book_dir);
    let wait = if args.no_wait {
        lock::Wait::No
    } else {
        lock::Wait::Yes
    };
    let _lock = lock::BookLock::acquire(&dirs.root, wait)?;
    if publish::recover_now(&dirs)? {
        eprintln!(
            "note: an earlier run on {} was interrupted; the book is the one published last, \
             and the run's leftovers are removed",
            dirs.root.display()
        );
    }
    let mut out = outputs::Outputs::default();
    stages::run_all(&inputs, spinbot, &mut out)?;
    let (results, mut files) = out.into_parts()?;
    publish::add_math_assets(&mut files);
    let had_pdf = [pdf::SUBMISSION_PDF, pdf::BOOK_PDF]
        .iter()
        .any(|name| dirs.build().join(name).exists());
    let run = stage("book", || {
        publish::write_and_build(&dirs, &files, results, job.as_ref())
    })?;
    if job.is_none() && had_pdf {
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
        publish::BookDirs::new(root)
            .build()
            .join("index.html")
            .display()
    ));
    Ok(())
}
