//! Building the book in a run's own directory and publishing it with one rename.
//!
//! A run works in `BOOK/.stage/RUN/` (RUN is its run id, also written into
//! [`RUN_ID_FILE`]). It copies the book's sources to `RUN/book/`, writes the
//! generated tables, figures and `results.json` from memory into that copy's
//! `src/generated/`, and builds and checks the copy (and prints its PDFs)
//! into `RUN/build/`. So mdBook reads every include, image and stylesheet of
//! the run from the run's own copy, never from `BOOK/src/generated/`; an
//! include outside `generated/` (the library code the chapters quote by
//! relative path) is pointed at the book's own sources.
//!
//! `BOOK/build` is a symbolic link to the published run's `build/`. A run
//! publishes by renaming a new link onto it: rename(2) replaces a link in one
//! atomic step (a directory it cannot replace, and swapping two directories
//! needs Linux's renameat2, which std lacks), so whenever a run is killed,
//! `BOOK/build` is the old book or the new one, whole. Then the run writes
//! `BOOK/src/generated/`, a copy of its own for readers and for `mdbook
//! serve`, with the run id last, and removes the other runs' directories.
//! The steps, which the test hooks name: `stage`, `build`, `aside`,
//! `publish`, `copy`, `tidy`.
//!
//! Every run first calls [`recover`], under the book's lock (see
//! [`crate::book::lock`]): it removes every directory of `.stage/` but the
//! published run's, and copies `src/generated/` again when its run id is not
//! the published run's. A failure before the rename, Ctrl-C and SIGTERM do
//! the same at once (then exit with [`INTERRUPTED_STATUS`]), which puts the
//! previous book back; after the rename it completes the new one. Once a
//! book is published it stays so: a directory of another run that cannot
//! be removed, or a copy that cannot be written, is a warning (the run
//! succeeds, and the next one tries again), never an error.
//!
//! A `build/` that is a directory (from before the link, or made by hand) is
//! moved to `.stage/aside/build` just before the first link replaces it
//! (step `aside`), and [`recover`] moves it back if the run ends in between:
//! the only moment at which `BOOK/build` is missing.
//!
//! Test hooks, compiled only with the `test-hooks` feature (which the tests
//! enable): with `RLBOOK_TEST_STOP_AFTER=STEP` the process aborts right after
//! that step, as a kill would stop it; with `RLBOOK_TEST_PAUSE_AFTER=STEP` it
//! pauses there, for a signal to arrive; with `RLBOOK_TEST_FAIL=STEP` the
//! step fails before it starts, as a refused rename would.

use crate::book::lock::LOCK_FILE;
use crate::book::preprocess::{BookPreprocessor, GENERATED};
use crate::report::outputs::Results;
use anyhow::{Context, Result};
use mdbook_driver::MDBook;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{LazyLock, Mutex};

/// The bytes of `xtask/assets/math/<name>`, under that name.
macro_rules! math_asset {
    ($name:literal) => {
        (
            $name,
            include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/math/", $name)),
        )
    };
}

/// The math stylesheet and fonts, as `pulldown-latex` ships them (copied
/// into `xtask/assets/math/`, whose README says from which version).
const MATH_ASSETS: [(&str, &[u8]); 5] = [
    math_asset!("styles.css"),
    math_asset!("font/latinmodern-math.woff2"),
    math_asset!("font/lmroman12-regular.woff2"),
    math_asset!("font/lmroman12-bold.woff2"),
    math_asset!("font/lmroman12-italic.woff2"),
];

/// Adds the math stylesheet and fonts to the generated files.
///
/// `book.toml` loads the stylesheet as `additional-css` from
/// `src/generated/math/styles.css`, which mdBook copies to that same path
/// under the build directory, while the fonts arrive with the rest of `src/`
/// at `generated/math/font/`; the stylesheet's font URLs are rewritten to
/// reach them from there.
pub fn add_math_assets(files: &mut BTreeMap<String, Vec<u8>>) {
    for (name, bytes) in MATH_ASSETS {
        let mut bytes = bytes.to_vec();
        if name == "styles.css" {
            let css = String::from_utf8_lossy(&bytes)
                .replace("url('font/", "url('../../../generated/math/font/");
            bytes = css.into_bytes();
        }
        files.insert(format!("math/{name}"), bytes);
    }
}

/// The part of `SUMMARY.md` whose chapters the submission holds, after the
/// chapters before any part (the title page).
pub const SUBMISSION_PART: &str = "The homework";

/// Which book to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Every chapter.
    Full,
    /// The title page and the homework's chapters, for the submission PDF,
    /// with the submission stylesheet (no equation checks).
    Submission,
}

/// The fact that tells the chapters they are built for the submission: the
/// meta stage writes it false, the submission's build sets it true.
pub const SUBMISSION_KEY: (&str, &str) = ("meta", "submission");

/// The stylesheet only the submission loads.
const SUBMISSION_CSS: &str = "theme/submission.css";

/// The explorers' script and stylesheet, which the submission does not load.
pub const EXPLORER_JS: &str = "theme/explorer.js";
const EXPLORER_CSS: &str = "theme/explorer.css";

/// What a run with PDFs needs to know.
pub struct PdfJob {
    /// The Chromium that prints them, found before the run computes anything.
    pub chromium: PathBuf,
    /// The PDFs' author (the student).
    pub author: String,
    /// How long one Chromium run may take.
    pub timeout: std::time::Duration,
    /// How the PDFs use the stages' cache: one made from the same inputs
    /// is taken from it, unless `--recompute` asks for a print.
    pub cache: crate::report::cache::Use,
}

/// The file in `generated/` and in `build/` holding the id of the run that wrote it.
pub const RUN_ID_FILE: &str = ".run-id";

/// mdBook's settings file, in the book's directory.
pub const BOOK_TOML: &str = "book.toml";

/// The chapters' table of contents, relative to the book's directory.
pub const SUMMARY_MD: &str = "src/SUMMARY.md";

/// The directory in the book directory that holds one directory per run.
pub const STAGE: &str = ".stage";

/// Where a `build/` that is a directory waits, in [`STAGE`], while the
/// first link replaces it (no run id is this name).
const ASIDE: &str = "aside";

/// Paths of the book.
pub struct BookDirs {
    /// `book/`
    pub root: PathBuf,
}

impl BookDirs {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        BookDirs { root: root.into() }
    }
    pub fn generated(&self) -> PathBuf {
        self.root.join("src").join(GENERATED)
    }
    pub fn build(&self) -> PathBuf {
        self.root.join("build")
    }
    fn stage(&self) -> PathBuf {
        self.root.join(STAGE)
    }
    /// The copy of the book's sources that run `run` builds.
    fn staged_book(&self, run: &str) -> PathBuf {
        self.stage().join(run).join("book")
    }
    fn staged_generated(&self, run: &str) -> PathBuf {
        self.staged_book(run).join("src").join(GENERATED)
    }
    fn aside(&self) -> PathBuf {
        self.stage().join(ASIDE).join("build")
    }
    /// What `build` links to, relative to the book: `.stage/RUN/build`.
    fn link_target(run: &str) -> PathBuf {
        Path::new(STAGE).join(run).join("build")
    }
    /// The run whose book `build` links to, if it is a link of ours.
    fn published(&self) -> Option<String> {
        let target = fs::read_link(self.build()).ok()?;
        let run = target.iter().nth(1)?.to_str()?.to_string();
        (target == Self::link_target(&run)).then_some(run)
    }
}

/// The book and the run this process is publishing, for the interrupt
/// handler. Every step runs while holding it, so the handler never undoes
/// half a step (nor races mdBook writing into `.stage/`); a Ctrl-C during
/// the book's build takes effect when the build is done, and one during a
/// print at once, since the handler first stops the browsers.
static PUBLISHING: Mutex<Option<(PathBuf, String)>> = Mutex::new(None);

/// Set by the interrupt handler before it waits for [`PUBLISHING`]: the
/// publishing thread then takes no further step and leaves the lock to it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Exit status after Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
pub const INTERRUPTED_STATUS: i32 = 130;

/// Installs the Ctrl-C / SIGTERM handler: it stops a print in progress
/// (its browser is in a process group of its own, which the signal does
/// not reach), rolls back a publish in progress (or, once the new book is
/// published, completes it), says which, and exits with
/// [`INTERRUPTED_STATUS`].
pub fn handle_interrupts() -> Result<()> {
    ctrlc::set_handler(|| {
        // The print's step then fails at once and leaves the lock below.
        crate::book::chromium::stop_all();
        INTERRUPTED.store(true, Ordering::SeqCst);
        let state = PUBLISHING.lock().unwrap_or_else(|e| e.into_inner());
        let message = match &*state {
            None => "interrupted: this run published nothing".to_string(),
            Some((root, run)) => {
                let dirs = BookDirs::new(root);
                match recover(&dirs) {
                    Ok(_) if dirs.published().as_ref() == Some(run) => {
                        "interrupted after the new book was published: it stays".to_string()
                    }
                    Ok(_) => "interrupted: the book is as it was before this run".to_string(),
                    Err(e) => format!("interrupted, and tidying the book failed: {e:#}"),
                }
            }
        };
        eprintln!("{message}");
        std::process::exit(INTERRUPTED_STATUS);
    })
    .context("installing the Ctrl-C handler")
}

/// Finishes or undoes what an interrupted run left (see the [module
/// docs](self)); `true` when there was something. Idempotent: interrupted
/// itself, it is simply run again.
pub fn recover(dirs: &BookDirs) -> Result<bool> {
    let mut repaired = false;
    if fs::symlink_metadata(dirs.build()).is_err() && dirs.aside().is_dir() {
        rename(&dirs.aside(), &dirs.build())?;
        repaired = true;
    }
    let published = dirs.published();
    if let Some(run) = &published {
        let id = |dir: &Path| fs::read(dir.join(RUN_ID_FILE)).ok();
        let staged = id(&dirs.staged_generated(run));
        if staged.is_some() && staged != id(&dirs.generated()) {
            match copy_generated(dirs, run) {
                Ok(()) => repaired = true,
                Err(e) => warn_tidy(&e),
            }
        }
    }
    let stage = dirs.stage();
    if stage.is_dir() {
        let entries =
            fs::read_dir(&stage).with_context(|| format!("reading {}", stage.display()))?;
        for entry in entries {
            let entry = entry.with_context(|| format!("reading {}", stage.display()))?;
            if published
                .as_deref()
                .is_some_and(|run| entry.file_name() == run)
            {
                continue;
            }
            let path = entry.path();
            let removed = if entry.file_type()?.is_dir() {
                remove_dir(&path)
            } else {
                fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))
            };
            // What is left of another run takes space but is never read.
            match removed {
                Ok(()) => repaired = true,
                Err(e) => warn_tidy(&e),
            }
        }
    }
    Ok(repaired)
}

/// [`recover`], safe from the interrupt handler: a Ctrl-C during it waits
/// until it is done.
pub fn recover_now(dirs: &BookDirs) -> Result<bool> {
    let _state = publishing();
    recover(dirs)
}

/// The interrupt lock (see [`PUBLISHING`]), for the publishing thread:
/// once the handler has asked for it, this thread waits for the handler to
/// end the process instead. A thread that panicked holding the lock left
/// nothing half done that it protects, so poisoning is ignored.
fn publishing() -> std::sync::MutexGuard<'static, Option<(PathBuf, String)>> {
    while INTERRUPTED.load(Ordering::SeqCst) {
        std::thread::park();
    }
    PUBLISHING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Writes `files` into a copy of the book's sources, builds it with
/// `results` and publishes it (see the [module docs](self)). On failure the
/// previous book stays.
///
/// Returns the run id.
pub fn write_and_build(
    dirs: &BookDirs,
    files: &BTreeMap<String, Vec<u8>>,
    results: Results,
    pdf: Option<&PdfJob>,
) -> Result<String> {
    // Normally done by the run already; a leftover here must not stay.
    recover_now(dirs)?;
    let run = new_run_id();
    *publishing() = Some((dirs.root.clone(), run.clone()));
    let outcome = publish(dirs, &run, files, results, pdf);
    let _state = publishing();
    match outcome {
        Ok(()) => Ok(run),
        Err(e) => match recover(dirs) {
            Ok(_) => Err(e),
            Err(undo) => Err(e.context(format!(
                "and tidying the book failed too: {undo:#}; the next run retries"
            ))),
        },
    }
}

/// The steps of [`write_and_build`].
fn publish(
    dirs: &BookDirs,
    run: &str,
    files: &BTreeMap<String, Vec<u8>>,
    results: Results,
    pdf: Option<&PdfJob>,
) -> Result<()> {
    let sources = absolute(&dirs.root.join("src"))?;
    let book = absolute(&dirs.staged_book(run))?;
    let new_build = absolute(&dirs.stage().join(run).join("build"))?;
    let run_id = format!("{run}\n");
    step("stage", || {
        copy_sources(&dirs.root, &book)?;
        let generated = book.join("src").join(GENERATED);
        for (name, bytes) in files {
            write_file(&generated.join(name), bytes)?;
        }
        write_file(&generated.join(RUN_ID_FILE), run_id.as_bytes())
    })?;
    step("build", || {
        // mdBook's errors name the copy, which is removed with the run: they
        // are to name the book's own files.
        let own_paths = |e: anyhow::Error| {
            let (copy, own) = (book.display().to_string(), dirs.root.display().to_string());
            anyhow::anyhow!("{}", format!("{e:#}").replace(&copy, &own))
        };
        let title = build(&book, &sources, &new_build, results.clone(), Variant::Full)
            .map_err(own_paths)?;
        check(&new_build)?;
        if let Some(job) = pdf {
            print_pdfs(
                dirs,
                &book,
                &sources,
                &new_build,
                &title,
                results.clone(),
                job,
            )
            .map_err(own_paths)?;
        }
        write_file(&new_build.join(RUN_ID_FILE), run_id.as_bytes())
    })?;
    step("aside", || match fs::symlink_metadata(dirs.build()) {
        Ok(meta) if meta.is_dir() => {
            let aside = dirs.aside();
            let parent = aside.parent().expect("aside is in the stage");
            fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
            rename(&dirs.build(), &aside)
        }
        _ => Ok(()),
    })?;
    step("publish", || {
        let link = dirs.stage().join(run).join("build.link");
        std::os::unix::fs::symlink(BookDirs::link_target(run), &link)
            .with_context(|| format!("creating the link {}", link.display()))?;
        rename(&link, &dirs.build())
    })?;
    // The book is published: what is left copies and tidies, and a failure
    // there is a warning (the next run's recovery tries again).
    if let Err(e) = step("copy", || copy_generated(dirs, run)) {
        warn_tidy(&e);
    }
    if let Err(e) = step("tidy", || recover(dirs).map(drop)) {
        warn_tidy(&e);
    }
    Ok(())
}

/// Says that tidying the book after its publication failed: the book as
/// published stands, and the next run tries again.
fn warn_tidy(e: &anyhow::Error) {
    eprintln!(
        "warning: the book is published, but tidying it failed: {e:#}; the next run tries again"
    );
}

/// Writes `src/generated/` as a copy of run `run`'s, its run id last: a
/// copy with the published run's id is whole. Its files are hard links to
/// the run's where the file system allows (the run's are never written
/// again), which spares writing them twice.
fn copy_generated(dirs: &BookDirs, run: &str) -> Result<()> {
    let from = dirs.staged_generated(run);
    let to = dirs.generated();
    if fs::symlink_metadata(&to).is_ok() {
        remove_dir(&to)?;
    }
    copy_tree(&from, &to, &[RUN_ID_FILE], Copy::Link)?;
    copy_file(&from.join(RUN_ID_FILE), &to.join(RUN_ID_FILE), Copy::Link)
}

fn rename(from: &Path, to: &Path) -> Result<()> {
    fs::rename(from, to)
        .with_context(|| format!("moving {} to {}", from.display(), to.display()))?;
    sync_dir(to.parent());
    Ok(())
}

fn remove_dir(dir: &Path) -> Result<()> {
    fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().expect("a file has a directory");
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// mdBook resolves a relative build directory against the book's root.
fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path).with_context(|| format!("resolving {}", path.display()))
}

/// Flushes a directory's entries to disk, so that a rename survives a power
/// loss. Best effort: not every file system lets a directory be opened for
/// this.
fn sync_dir(dir: Option<&Path>) {
    if let Some(dir) = dir
        && let Ok(d) = fs::File::open(dir)
    {
        let _ = d.sync_all();
    }
}

/// A fresh run id: the time and this process's id.
fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{nanos:x}-{}", std::process::id())
}

/// Runs publish step `name` under the interrupt lock, with the test hooks
/// of the [module docs](self) when they are compiled in.
#[cfg_attr(not(feature = "test-hooks"), allow(unused_variables))]
fn step<T>(name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let guard = publishing();
    #[cfg(feature = "test-hooks")]
    anyhow::ensure!(
        !hook("RLBOOK_TEST_FAIL", name),
        "step `{name}` failed (RLBOOK_TEST_FAIL={name}, a stand-in for a refused rename)"
    );
    let value = f()?;
    drop(guard);
    #[cfg(feature = "test-hooks")]
    if hook("RLBOOK_TEST_STOP_AFTER", name) {
        eprintln!("RLBOOK_TEST_STOP_AFTER={name}: aborting");
        std::process::abort();
    } else if hook("RLBOOK_TEST_PAUSE_AFTER", name) {
        // Time for a test to send a signal.
        eprintln!("RLBOOK_TEST_PAUSE_AFTER={name}: pausing");
        std::thread::sleep(std::time::Duration::from_secs(3));
    }
    Ok(value)
}

/// Whether the test hook `variable` names step `step`.
#[cfg(feature = "test-hooks")]
fn hook(variable: &str, step: &str) -> bool {
    std::env::var(variable).is_ok_and(|v| v == step)
}

/// mdBook's include directives as its `links` preprocessor finds them (its
/// own pattern): an escaped `\{{#…}}`, or `{{#KIND TARGET …}}`.
static LINK: LazyLock<regex::Regex> = LazyLock::new(|| {
    regex::Regex::new(r"\\\{\{\#.*\}\}|\{\{\s*\#([a-zA-Z0-9_]+)\s+([^}]+)\}\}")
        .expect("the pattern is valid")
});

/// Points every relative include of the chapters whose file is not under
/// `generated/` at the book's own sources `sources` (absolute): the staged
/// copy holds the run's generated files, but what lies outside the book
/// (the library code the chapters quote) only the book's own place reaches.
fn include_from(book: &mut mdbook_preprocessor::book::Book, sources: &Path) {
    book.for_each_chapter_mut(|ch| {
        let Some(dir) = ch.path.as_deref().and_then(Path::parent) else {
            return;
        };
        let mut content = String::with_capacity(ch.content.len());
        let mut last = 0;
        for cap in LINK.captures_iter(&ch.content) {
            let (Some(kind), Some(rest)) = (cap.get(1), cap.get(2)) else {
                continue;
            };
            let token = rest.as_str().split_whitespace().next().unwrap_or("");
            let path = match kind.as_str() {
                "include" | "rustdoc_include" => token.split(':').next().unwrap_or(""),
                "playground" | "playpen" => token,
                _ => continue,
            };
            if path.is_empty() || Path::new(path).is_absolute() || generated(&dir.join(path)) {
                continue;
            }
            let at = rest.start() + rest.as_str().find(path).unwrap_or(0);
            content.push_str(&ch.content[last..at]);
            content.push_str(&sources.join(dir).join(path).to_string_lossy());
            last = at + path.len();
        }
        content.push_str(&ch.content[last..]);
        ch.content = content;
    });
}

/// Whether `path`, relative to `src/`, names a file below `generated/`.
fn generated(path: &Path) -> bool {
    let mut parts: Vec<&std::ffi::OsStr> = Vec::new();
    for c in path.components() {
        match c {
            Component::Normal(name) => parts.push(name),
            Component::CurDir => {}
            Component::ParentDir if parts.pop().is_some() => {}
            _ => return false,
        }
    }
    parts.len() > 1 && parts[0] == GENERATED
}
/// The book check of [`crate::book::check`], as an error listing every problem.
fn check(build: &Path) -> Result<()> {
    let problems = crate::book::check::book(build)?;
    if problems.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
    anyhow::bail!(
        "the built book has {} problem(s):\n{}",
        problems.len(),
        list.join("\n")
    )
}

/// Makes the submission (from a book of the homework's chapters built
/// beside the new build, then removed) and the whole book into
/// `new_build`, each taken from the cache when its inputs are unchanged
/// (see [`crate::book::pdf`]), else printed. The two prints
/// run at once, each its own Chromium: the whole book's starts while the
/// submission is still being built.
fn print_pdfs(
    dirs: &BookDirs,
    book: &Path,
    sources: &Path,
    new_build: &Path,
    title: &str,
    results: Results,
    job: &PdfJob,
) -> Result<()> {
    use crate::book::pdf;
    let start = std::time::Instant::now();
    let run_dir = new_build
        .parent()
        .expect("a build is in its run's directory");
    let info = |subject: &str| pdf::Info {
        title: title.to_string(),
        author: job.author.clone(),
        subject: subject.to_string(),
    };
    let make =
        |print: &pdf::Print| pdf::make(&job.chromium, print, job.cache, run_dir, job.timeout);
    let whole = pdf::Print {
        book: new_build.to_path_buf(),
        page: PathBuf::from(pdf::PRINT_PAGE),
        pdf: new_build.join(pdf::BOOK_PDF),
        info: info(pdf::BOOK_SUBJECT),
    };
    let (submission, whole) = std::thread::scope(|scope| {
        let whole = scope.spawn(|| make(&whole));
        let submission = (|| {
            let dir = new_build.with_file_name("submission");
            build(book, sources, &dir, results, Variant::Submission)?;
            check(&dir).context("checking the submission")?;
            let made = make(&pdf::Print {
                book: dir.clone(),
                page: PathBuf::from(pdf::PRINT_PAGE),
                pdf: new_build.join(pdf::SUBMISSION_PDF),
                info: info(pdf::SUBMISSION_SUBJECT),
            })?;
            fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
            Ok::<_, anyhow::Error>(made)
        })();
        let whole = whole
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (submission, whole)
    });
    let (submission, whole) = match (submission, whole) {
        (Ok(s), Ok(w)) => (s, w),
        (Err(e), Ok(_)) | (Ok(_), Err(e)) => return Err(e),
        (Err(e), Err(other)) => {
            // The first's whole story; of the second, what failed.
            let other = format!("{other:#}");
            let what = other.lines().next().unwrap_or_default();
            anyhow::bail!("{e:#}\nand {what}");
        }
    };
    let describe = |p: &pdf::Printed| {
        if p.kept {
            format!("{} pages, {}", p.pages, pdf::KEPT_NOTE)
        } else {
            format!("{} pages", p.pages)
        }
    };
    crate::report::console::print_timing_with(
        "pdf",
        start.elapsed(),
        &format!(
            "{} ({}), {} ({})",
            dirs.build().join(pdf::SUBMISSION_PDF).display(),
            describe(&submission),
            pdf::BOOK_PDF,
            describe(&whole)
        ),
    );
    Ok(())
}

/// Builds the book at `root` into `build_dir` with our preprocessor
/// in-process, its includes outside `generated/` taken from `sources` (see
/// [`include_from`]); returns the book's title.
fn build(
    root: &Path,
    sources: &Path,
    build_dir: &Path,
    mut results: Results,
    variant: Variant,
) -> Result<String> {
    let (section, key) = SUBMISSION_KEY;
    results.values[section][key] = (variant == Variant::Submission).into();
    let mut book =
        MDBook::load(root).with_context(|| format!("loading the book {}", root.display()))?;
    book.config.build.build_dir = build_dir.to_path_buf();
    include_from(&mut book.book, sources);
    if variant == Variant::Submission {
        keep_submission_chapters(&mut book.book)?;
        // The submission shows no explorer (its chapters leave them out),
        // so its pages load neither their stylesheet nor their script.
        let mut css: Vec<String> = book
            .config
            .get::<Vec<String>>("output.html.additional-css")?
            .unwrap_or_default()
            .into_iter()
            .filter(|f| f != EXPLORER_CSS)
            .collect();
        css.push(SUBMISSION_CSS.to_string());
        book.config.set("output.html.additional-css", css)?;
        book.config.set("output.html.search.enable", false)?;
        let js: Vec<String> = book
            .config
            .get::<Vec<String>>("output.html.additional-js")?
            .unwrap_or_default()
            .into_iter()
            .filter(|f| f != EXPLORER_JS)
            .collect();
        book.config.set("output.html.additional-js", js)?;
    }
    book.with_preprocessor(BookPreprocessor::with_results(results));
    // mdBook's errors are anyhow's: their chain, which says where, goes on as it is.
    book.build()?;
    Ok(book.config.book.title.clone().unwrap_or_default())
}

/// Keeps the chapters before the first part, those of [`SUBMISSION_PART`],
/// and the references (the chapter that lists the bibliography), which the
/// answers cite.
fn keep_submission_chapters(book: &mut mdbook_preprocessor::book::Book) -> Result<()> {
    use mdbook_preprocessor::book::BookItem;
    let mut part: Option<String> = None;
    let mut found = false;
    book.items.retain(|item| {
        if let BookItem::PartTitle(title) = item {
            part = Some(title.clone());
            found |= title == SUBMISSION_PART;
        }
        let references =
            matches!(item, BookItem::Chapter(ch) if ch.content.contains(crate::book::cite::BIBLIOGRAPHY));
        references
            || match &part {
                None => true,
                Some(title) => title == SUBMISSION_PART,
            }
    });
    anyhow::ensure!(
        found,
        "SUMMARY.md has no part `# {SUBMISSION_PART}`: the submission's chapters are unknown"
    );
    Ok(())
}

/// What a build writes into a book directory, and its lock, left out of
/// [`copy_sources`].
const BOOK_OUTPUTS: [&str; 5] = ["build", MDBOOK_BUILD, STAGE, GENERATED, LOCK_FILE];

/// Where the mdBook CLI builds the book (`build-dir` of `book.toml`): beside
/// `build/`, so that `mdbook build` and `mdbook serve` never replace what a
/// report run published.
pub const MDBOOK_BUILD: &str = "mdbook-build";

/// Copies a book's sources, not what a build writes, from `from` to `to`.
pub fn copy_sources(from: &Path, to: &Path) -> Result<()> {
    copy_tree(from, to, &BOOK_OUTPUTS, Copy::Bytes)
}

/// How [`copy_tree`] copies a file.
#[derive(Clone, Copy, PartialEq)]
enum Copy {
    Bytes,
    /// A hard link, else the bytes.
    Link,
}

/// Copies the directory `from` to `to`, but no file or directory named in `skip`.
fn copy_tree(from: &Path, to: &Path, skip: &[&str], how: Copy) -> Result<()> {
    fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let name = entry.file_name();
        if skip.iter().any(|s| name == *s) {
            continue;
        }
        let target = to.join(&name);
        if entry.file_type()?.is_dir() {
            copy_tree(&entry.path(), &target, skip, how)?;
        } else {
            copy_file(&entry.path(), &target, how)?;
        }
    }
    Ok(())
}

fn copy_file(from: &Path, to: &Path, how: Copy) -> Result<()> {
    if how == Copy::Link && fs::hard_link(from, to).is_ok() {
        return Ok(());
    }
    fs::copy(from, to).with_context(|| format!("copying {}", from.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one check of the chapters' directives: the stages run on the
    /// shipped data, their results go through `results.json` (the JSON the
    /// book gets, on the CLI path too), and both the book and the submission
    /// are built from a copy of the chapters. Every directive must resolve,
    /// and none may be left in a page.
    #[test]
    fn every_directive_of_every_chapter_resolves_against_the_stages_results() {
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let root = std::env::temp_dir().join(format!("xtask-directives-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        copy_sources(&workspace.join("book"), &root).unwrap();
        let shipped = workspace.join(crate::report::stages::SHIPPED_SPINBOT_DATA);
        let inputs = crate::report::stages::Inputs {
            // No bench measurements here: the appendix says so instead.
            root: root.clone(),
            spinbot_path: shipped.clone(),
            spinbot_display: crate::report::stages::SHIPPED_SPINBOT_DATA.to_string(),
            shipped_spinbot: shipped,
            student: crate::report::student::Student::default(),
            // Every stage computed, and nothing left beside the test binary.
            cache: crate::report::cache::Use::Off,
        };
        let mut out = crate::report::outputs::Outputs::default();
        let bytes = crate::report::stages::read_spinbot_file(&inputs.spinbot_path).unwrap();
        crate::report::stages::run_all(&inputs, bytes, &mut out).unwrap();
        let (_, mut files) = out.into_parts().unwrap();
        add_math_assets(&mut files);
        let generated = root.join("src").join(GENERATED);
        fs::create_dir_all(&generated).unwrap();
        for (name, bytes) in &files {
            let path = generated.join(name);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(path, bytes).unwrap();
        }
        let json = String::from_utf8(files["results.json"].clone()).unwrap();
        for variant in [Variant::Full, Variant::Submission] {
            let results = Results::from_json(&json, "results.json").unwrap();
            let build_dir = root.join(format!("build-{variant:?}"));
            build(&root, &root.join("src"), &build_dir, results, variant)
                .unwrap_or_else(|e| panic!("{e:#}"));
            let print = fs::read_to_string(build_dir.join("print.html")).unwrap();
            let left = crate::book::directive::parse(&print).unwrap();
            assert!(left.is_empty(), "{variant:?}: {left:?}");
        }
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_preprocessor_error_keeps_its_causes() {
        let root = std::env::temp_dir().join(format!("xtask-chain-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(root.join("src")).unwrap();
        fs::write(root.join("book.toml"), "[book]\ntitle = \"T\"\n").unwrap();
        fs::write(root.join("src/SUMMARY.md"), "# S\n\n- [C](c.md)\n").unwrap();
        fs::write(root.join("src/c.md"), "# C\n\n{{needs a.nope}}\n").unwrap();
        let results = Results::from_json(r#"{"a": {}}"#, "results.json").unwrap();
        let err = build(
            &root,
            &root.join("src"),
            &root.join("build"),
            results,
            Variant::Full,
        )
        .unwrap_err();
        let chain: Vec<String> = err.chain().map(ToString::to_string).collect();
        assert_eq!(chain[0], "chapter `C`", "{chain:?}");
        assert!(
            chain.len() >= 3 && err.root_cause().to_string().contains("`nope`"),
            "{chain:?}"
        );
        fs::remove_dir_all(&root).unwrap();
    }

    /// A book directory whose published run is `id`, with its copy of
    /// `generated/`.
    fn published(dir: &Path, id: &str) -> BookDirs {
        let dirs = BookDirs::new(dir);
        staged(&dirs, id);
        std::os::unix::fs::symlink(BookDirs::link_target(id), dirs.build()).unwrap();
        copy_generated(&dirs, id).unwrap();
        dirs
    }

    /// Run `id`'s directory, as it is after step `build`.
    fn staged(dirs: &BookDirs, id: &str) {
        let build = dirs.stage().join(id).join("build");
        for d in [dirs.staged_generated(id), build] {
            fs::create_dir_all(&d).unwrap();
            fs::write(d.join(RUN_ID_FILE), id).unwrap();
        }
    }

    fn ids(dirs: &BookDirs) -> (String, String) {
        let read = |d: PathBuf| fs::read_to_string(d.join(RUN_ID_FILE)).unwrap_or_default();
        (read(dirs.generated()), read(dirs.build()))
    }

    fn stage_holds(dirs: &BookDirs) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dirs.stage())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// Each state a kill can leave between the steps of a publish of run
    /// `new` over run `old`: the next run's recovery leaves the book of one
    /// run, `generated/` from the same run, and nothing else staged.
    #[test]
    fn recovery_leaves_the_published_book_with_its_generated_files() {
        let root = std::env::temp_dir().join(format!("xtask-recover-{}", std::process::id()));
        type Kill = fn(&BookDirs);
        let states: [(&str, Kill, &str); 5] = [
            (
                "stage",
                |d| fs::create_dir_all(d.staged_generated("new")).unwrap(),
                "old",
            ),
            ("build", |d| staged(d, "new"), "old"),
            (
                "publish",
                |d| {
                    staged(d, "new");
                    fs::remove_file(d.build()).unwrap();
                    std::os::unix::fs::symlink(BookDirs::link_target("new"), d.build()).unwrap();
                },
                "new",
            ),
            (
                "copy, halfway",
                |d| {
                    staged(d, "new");
                    fs::remove_file(d.build()).unwrap();
                    std::os::unix::fs::symlink(BookDirs::link_target("new"), d.build()).unwrap();
                    fs::remove_file(d.generated().join(RUN_ID_FILE)).unwrap();
                },
                "new",
            ),
            (
                "aside",
                |d| {
                    // `build/` a directory of run old, moved aside.
                    staged(d, "new");
                    let real = d.stage().join("old").join("build");
                    fs::remove_file(d.build()).unwrap();
                    fs::create_dir_all(d.aside().parent().unwrap()).unwrap();
                    fs::rename(real, d.aside()).unwrap();
                },
                "old",
            ),
        ];
        for (after, kill, expected) in states {
            let _ = fs::remove_dir_all(&root);
            let dirs = published(&root, "old");
            kill(&dirs);
            assert!(recover(&dirs).unwrap(), "{after}");
            assert_eq!(ids(&dirs), (expected.into(), expected.into()), "{after}");
            let left: Vec<String> = dirs.published().into_iter().collect();
            assert_eq!(stage_holds(&dirs), left, "{after}");
            assert!(!recover(&dirs).unwrap(), "{after}: idempotent");
        }
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn only_a_link_of_the_stage_names_the_published_run() {
        let root = std::env::temp_dir().join(format!("xtask-link-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        let dirs = published(&root, "abc-1");
        assert_eq!(dirs.published().as_deref(), Some("abc-1"));
        for other in [
            "elsewhere/abc-1/build",
            ".stage/abc-1",
            ".stage/abc-1/build/x",
        ] {
            fs::remove_file(dirs.build()).unwrap();
            std::os::unix::fs::symlink(other, dirs.build()).unwrap();
            assert_eq!(dirs.published(), None, "{other}");
        }
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn includes_outside_generated_are_taken_from_the_books_own_sources() {
        use mdbook_preprocessor::book::{Book, BookItem, Chapter};
        let cases = [
            ("c.md", "{{#include generated/t.md}}", None),
            ("c.md", "{{#include generated/../generated/u.md}}", None),
            ("c.md", "{{#title T}} \\{{#include ../../src/e.rs}}", None),
            (
                "c.md",
                "{{#include ../../src/a.rs:anchor}}",
                Some("{{#include /real/src/../../src/a.rs:anchor}}"),
            ),
            (
                "c.md",
                "{{ #rustdoc_include  ./generated/../b.rs:2:3 }}",
                Some("{{ #rustdoc_include  /real/src/./generated/../b.rs:2:3 }}"),
            ),
            (
                "part/c.md",
                "{{#include generated/t.md}} {{#playground c.rs editable}}",
                Some(
                    "{{#include /real/src/part/generated/t.md}} \
                     {{#playground /real/src/part/c.rs editable}}",
                ),
            ),
        ];
        for (path, text, expected) in cases {
            let chapter = Chapter::new("c", text.to_string(), path, vec![]);
            let mut book = Book::new_with_items(vec![BookItem::Chapter(chapter)]);
            include_from(&mut book, Path::new("/real/src"));
            let BookItem::Chapter(ch) = &book.items[0] else {
                unreachable!()
            };
            assert_eq!(ch.content, expected.unwrap_or(text), "{path}: {text}");
        }
    }

    #[test]
    fn a_refused_rename_names_both_paths() {
        let from = std::env::temp_dir().join("xtask-absent-source");
        let err = format!(
            "{:#}",
            rename(&from, Path::new("/nonexistent/target")).unwrap_err()
        );
        assert!(
            err.contains("xtask-absent-source") && err.contains("/nonexistent/target"),
            "{err}"
        );
    }
}
