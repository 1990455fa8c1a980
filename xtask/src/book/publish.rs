//! Writing the generated files and building the book, all or nothing.
//!
//! `BOOK/src/generated/` (the computed files) and `BOOK/build/` (the book
//! built from them) are published as one unit: after any run, however it
//! ended, a next run finds both from one and the same run. Each run writes a
//! run id into both ([`RUN_ID_FILE`]), so this can be checked.
//!
//! # The journal
//!
//! mdBook reads the chapters' includes and images from `src/generated/`, so
//! the new `generated/` must be in place while the book is built. A run
//! therefore stages everything in `BOOK/.stage/` and keeps a journal there:
//!
//! 1. create `.stage/` and write the journal (run id; whether `generated/`
//!    and `build/` existed), atomically;
//! 2. write the new files to `.stage/generated.new/`;
//! 3. move `src/generated/` to `.stage/generated.old/` (if it existed);
//! 4. move `.stage/generated.new/` to `src/generated/`;
//! 5. build and check the book (and print its PDF) into `.stage/build.new/`;
//! 6. move `build/` to `.stage/build.old/` (if it existed);
//! 7. move `.stage/build.new/` to `build/`;
//! 8. append `committed` to the journal;
//! 9. remove the old copies;
//! 10. remove `.stage/`.
//!
//! Before anything else (under the book's lock, see [`crate::book::lock`]) every
//! run calls [`recover`]: if `.stage/` exists, a predecessor was
//! interrupted. Committed, its new pair stands and `.stage/` is removed.
//! Not committed, the previous pair is moved back from `.stage/` and
//! `.stage/` removed. A failure in any of steps 1–8 (a rename refused with
//! EBUSY or EPERM, a full disk, a book check that fails) does the same
//! rollback at once and names the path; Ctrl-C and SIGTERM do it too, then
//! exit with status 130. Only a kill that cannot be handled (SIGKILL, power
//! loss) leaves the rollback to the next run. Nothing is deleted that is the
//! only copy of a published file.
//!
//! Test hooks: with `RLBOOK_TEST_STOP_AFTER_STEP=k` the process aborts
//! right after step k, as a kill would stop it; with
//! `RLBOOK_TEST_PAUSE_AFTER_STEP=k` it pauses there, for a signal to
//! arrive; with `RLBOOK_TEST_FAIL_STEP=k` step k fails as a refused rename
//! would.

use crate::book::preprocess::{GENERATED, ReportPreprocessor};
use crate::report::outputs::Results;
use anyhow::{Context, Result, anyhow};
use mdbook_driver::MDBook;
use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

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

/// The stylesheet only the submission loads.
const SUBMISSION_CSS: &str = "theme/submission.css";

/// What a run with PDFs needs to know.
pub struct PdfJob {
    /// The PDFs' author (the student).
    pub author: String,
    /// How long one Chromium run may take.
    pub timeout: std::time::Duration,
}

/// The file in `generated/` and in `build/` holding the id of the run that wrote it.
pub const RUN_ID_FILE: &str = ".run-id";

/// The staging directory's name in the book directory.
pub const STAGE: &str = ".stage";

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
    fn journal(&self) -> PathBuf {
        self.stage().join("journal")
    }
    fn generated_new(&self) -> PathBuf {
        self.stage().join("generated.new")
    }
    fn generated_old(&self) -> PathBuf {
        self.stage().join("generated.old")
    }
    fn build_new(&self) -> PathBuf {
        self.stage().join("build.new")
    }
    fn build_old(&self) -> PathBuf {
        self.stage().join("build.old")
    }
}

/// What the journal records (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
struct Journal {
    run: String,
    had_generated: bool,
    had_build: bool,
    committed: bool,
}

impl Journal {
    fn to_text(&self) -> String {
        format!(
            "run {}\nhad_generated {}\nhad_build {}\n",
            self.run, self.had_generated, self.had_build
        )
    }

    /// Parses a journal; `None` when it is incomplete (then nothing was
    /// moved yet, since step 1 writes it atomically before step 3).
    fn parse(text: &str) -> Option<Journal> {
        let mut lines = text.lines();
        let mut field = |key: &str| {
            lines
                .next()?
                .strip_prefix(key)?
                .strip_prefix(' ')
                .map(str::to_string)
        };
        let run = field("run")?;
        let had_generated = field("had_generated")?.parse().ok()?;
        let had_build = field("had_build")?.parse().ok()?;
        Some(Journal {
            run,
            had_generated,
            had_build,
            committed: text.lines().any(|l| l == "committed"),
        })
    }
}

/// What this process has done to the book, for the interrupt handler.
#[derive(Debug, Clone, PartialEq)]
enum Publishing {
    /// Nothing published (yet, or a failed publish was rolled back).
    Idle,
    /// A publish of the book at this directory is under way.
    Active(PathBuf),
    /// The new book is published.
    Done,
}

/// The state of the publish, for the interrupt handler. Every step runs
/// while holding it, so the handler never rolls back half a step (nor races
/// mdBook writing into `.stage/`); a Ctrl-C during the book's build takes
/// effect when the build is done.
static PUBLISHING: Mutex<Publishing> = Mutex::new(Publishing::Idle);

/// Set by the interrupt handler before it waits for [`PUBLISHING`]: the
/// publishing thread then takes no further step and leaves the lock to it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Exit status after Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
pub const INTERRUPTED_STATUS: i32 = 130;

/// Installs the Ctrl-C / SIGTERM handler: it rolls back a publish in
/// progress (or, if it had committed, finishes it), says which, and exits
/// with [`INTERRUPTED_STATUS`].
pub fn handle_interrupts() -> Result<()> {
    ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        let state = PUBLISHING.lock().unwrap_or_else(|e| e.into_inner());
        let message = match &*state {
            Publishing::Idle => "interrupted: this run published nothing".to_string(),
            Publishing::Done => {
                "interrupted after the new book was published: it stays".to_string()
            }
            Publishing::Active(root) => match recover(&BookDirs::new(root)) {
                Ok(Recovery::RolledBack) | Ok(Recovery::Nothing) => {
                    "interrupted: the book is as it was before this run".to_string()
                }
                Ok(Recovery::Completed) => {
                    "interrupted after the new book was published: it stays".to_string()
                }
                Err(e) => format!("interrupted, and restoring the book failed: {e:#}"),
            },
        };
        eprintln!("{message}");
        std::process::exit(INTERRUPTED_STATUS);
    })
    .context("installing the Ctrl-C handler")
}

/// What [`recover`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Recovery {
    /// No interrupted run.
    Nothing,
    /// An uncommitted run: the previous pair is back.
    RolledBack,
    /// A committed run: its pair stands, the leftovers are gone.
    Completed,
}

/// Restores a consistent pair after an interrupted run (see the [module
/// docs](self)). Idempotent: interrupted itself, it is simply run again.
pub fn recover(dirs: &BookDirs) -> Result<Recovery> {
    let stage = dirs.stage();
    if !stage.exists() {
        return Ok(Recovery::Nothing);
    }
    let journal = fs::read_to_string(dirs.journal())
        .ok()
        .and_then(|t| Journal::parse(&t));
    let outcome = match journal {
        Some(j) if j.committed => Recovery::Completed,
        Some(j) => {
            restore(&dirs.build(), &dirs.build_old(), j.had_build)?;
            restore(&dirs.generated(), &dirs.generated_old(), j.had_generated)?;
            Recovery::RolledBack
        }
        None => {
            // Step 1 writes the journal before anything is moved, so without
            // one nothing was; old copies here mean the journal was lost and
            // they may be the only ones.
            let old: Vec<PathBuf> = [dirs.generated_old(), dirs.build_old()]
                .into_iter()
                .filter(|d| d.exists())
                .collect();
            if !old.is_empty() {
                let list: Vec<String> = old.iter().map(|d| d.display().to_string()).collect();
                anyhow::bail!(
                    "{} has no readable journal but holds {}: move them back to {} and {} \
                     by hand (or delete them), then remove {}",
                    stage.display(),
                    list.join(" and "),
                    dirs.generated().display(),
                    dirs.build().display(),
                    stage.display()
                );
            }
            Recovery::RolledBack
        }
    };
    remove_dir(&stage)?;
    Ok(outcome)
}

/// Puts the previous `live` directory back from `old`: the one at `live`,
/// if any, is the interrupted run's (removed). Without `old`, `live` was
/// never moved and stays, unless there was none before the run.
fn restore(live: &Path, old: &Path, existed: bool) -> Result<()> {
    if old.exists() {
        if live.exists() {
            remove_dir(live)?;
        }
        rename(old, live)?;
    } else if !existed && live.exists() {
        remove_dir(live)?;
    }
    Ok(())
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

/// Flushes a directory's entries to disk, so that a rename survives a power
/// loss in the order the journal assumes. Best effort: not every file system
/// lets a directory be opened for this.
fn sync_dir(dir: Option<&Path>) {
    if let Some(dir) = dir
        && let Ok(d) = fs::File::open(dir)
    {
        let _ = d.sync_all();
    }
}

/// How long `RLBOOK_TEST_PAUSE_AFTER_STEP` pauses: time for a test to send
/// a signal between two steps.
const TEST_PAUSE: std::time::Duration = std::time::Duration::from_secs(3);

/// The test hooks of the [module docs](self): the step after which to
/// abort or pause, and the step that fails.
fn test_hook(name: &str) -> Option<usize> {
    std::env::var(name).ok()?.parse().ok()
}

/// Runs publish step `k` under the interrupt lock, honouring the test hooks.
fn step<T>(k: usize, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let guard = publishing();
    if test_hook("RLBOOK_TEST_FAIL_STEP") == Some(k) {
        return Err(anyhow!(
            "step {k} failed (RLBOOK_TEST_FAIL_STEP={k}, a stand-in for a refused rename)"
        ));
    }
    let value = f()?;
    drop(guard);
    if test_hook("RLBOOK_TEST_STOP_AFTER_STEP") == Some(k) {
        eprintln!("RLBOOK_TEST_STOP_AFTER_STEP={k}: aborting");
        std::process::abort();
    }
    if test_hook("RLBOOK_TEST_PAUSE_AFTER_STEP") == Some(k) {
        eprintln!("RLBOOK_TEST_PAUSE_AFTER_STEP={k}: pausing");
        std::thread::sleep(TEST_PAUSE);
    }
    Ok(value)
}

/// A fresh run id: the time and this process's id.
fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{nanos:x}-{}", std::process::id())
}

/// Writes `files` as the new `generated/`, builds the book with `results`
/// and publishes both (see the [module docs](self)). On failure the
/// previous pair is restored.
///
/// Returns the path of the built `index.html` and the run id.
pub fn write_and_build(
    dirs: &BookDirs,
    files: &BTreeMap<String, Vec<u8>>,
    results: Results,
    pdf: Option<&PdfJob>,
) -> Result<(PathBuf, String)> {
    // Normally done by the run already; a leftover here must not be built on.
    recover_now(dirs)?;
    let journal = Journal {
        run: new_run_id(),
        had_generated: dirs.generated().exists(),
        had_build: dirs.build().exists(),
        committed: false,
    };
    *publishing() = Publishing::Active(dirs.root.clone());
    let published = publish(dirs, files, results, pdf, &journal);
    match published {
        Ok(()) => {
            let finished = finish(dirs);
            *publishing() = Publishing::Done;
            finished.map(|()| (dirs.build().join("index.html"), journal.run.clone()))
        }
        Err(e) => {
            let mut state = publishing();
            let undone = recover(dirs);
            *state = Publishing::Idle;
            match undone {
                Ok(_) => Err(e),
                Err(undo) => Err(e.context(format!(
                    "and restoring the previous book failed too: {undo:#}; the next run retries"
                ))),
            }
        }
    }
}

/// [`recover`], safe from the interrupt handler: a Ctrl-C during it waits
/// until it is done.
pub fn recover_now(dirs: &BookDirs) -> Result<Recovery> {
    let _state = publishing();
    recover(dirs)
}

/// The interrupt lock (see [`PUBLISHING`]), for the publishing thread:
/// once the handler has asked for it, this thread waits for the handler to
/// end the process instead. A thread that panicked holding the lock left
/// nothing half done that it protects, so poisoning is ignored.
fn publishing() -> std::sync::MutexGuard<'static, Publishing> {
    while INTERRUPTED.load(Ordering::SeqCst) {
        std::thread::park();
    }
    PUBLISHING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Steps 1–8.
fn publish(
    dirs: &BookDirs,
    files: &BTreeMap<String, Vec<u8>>,
    results: Results,
    pdf: Option<&PdfJob>,
    journal: &Journal,
) -> Result<()> {
    let stage = dirs.stage();
    step(1, || {
        fs::create_dir_all(&stage).with_context(|| format!("creating {}", stage.display()))?;
        write_durably(&dirs.journal(), journal.to_text().as_bytes())?;
        sync_dir(Some(&dirs.root));
        Ok(())
    })?;
    step(2, || {
        let new = dirs.generated_new();
        let run_id = (
            RUN_ID_FILE.to_string(),
            format!("{}\n", journal.run).into_bytes(),
        );
        for (name, bytes) in files.iter().chain([(&run_id.0, &run_id.1)]) {
            let path = new.join(name);
            let dir = path.parent().expect("a file has a directory");
            fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(())
    })?;
    step(3, || match journal.had_generated {
        true => rename(&dirs.generated(), &dirs.generated_old()),
        false => Ok(()),
    })?;
    step(4, || rename(&dirs.generated_new(), &dirs.generated()))?;
    step(5, || {
        // mdBook resolves a relative build directory against the book's root.
        let new_build = std::path::absolute(dirs.build_new())
            .with_context(|| format!("resolving {}", dirs.build_new().display()))?;
        build(&dirs.root, &new_build, results.clone(), Variant::Full)?;
        check(&new_build)?;
        if let Some(job) = pdf {
            print_pdfs(dirs, &new_build, results.clone(), job)?;
        }
        let id = new_build.join(RUN_ID_FILE);
        fs::write(&id, format!("{}\n", journal.run))
            .with_context(|| format!("writing {}", id.display()))
    })?;
    step(6, || match journal.had_build {
        true => rename(&dirs.build(), &dirs.build_old()),
        false => Ok(()),
    })?;
    step(7, || rename(&dirs.build_new(), &dirs.build()))?;
    step(8, || {
        let path = dirs.journal();
        let mut file = fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        file.write_all(b"committed\n")
            .and_then(|()| file.sync_all())
            .with_context(|| format!("writing {}", path.display()))
    })
}

/// Steps 9–10: the new pair is published; the old copies go. A failure here
/// leaves `.stage/` for the next run's [`recover`] and is an error all the
/// same (the disk may be full or read-only).
fn finish(dirs: &BookDirs) -> Result<()> {
    step(9, || {
        for old in [dirs.generated_old(), dirs.build_old()] {
            if old.exists() {
                remove_dir(&old)?;
            }
        }
        Ok(())
    })?;
    step(10, || remove_dir(&dirs.stage()))
}

/// Writes `bytes` to `path` via a temporary file and a rename, flushed to
/// disk: a reader sees the old file, nothing, or all of the new one.
fn write_durably(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let mut file = fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .with_context(|| format!("writing {}", tmp.display()))?;
    rename(&tmp, path)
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

/// Prints the submission (from a book of the homework's chapters built
/// beside the new build, then removed) and the whole book into `new_build`.
fn print_pdfs(dirs: &BookDirs, new_build: &Path, results: Results, job: &PdfJob) -> Result<()> {
    let start = std::time::Instant::now();
    let submission = std::path::absolute(dirs.stage().join("submission"))?;
    let title = build(&dirs.root, &submission, results, Variant::Submission)?;
    let info = |subject: &str| crate::book::pdf::Info {
        title: title.clone(),
        author: job.author.clone(),
        subject: subject.to_string(),
    };
    check(&submission).context("checking the submission")?;
    let pages = crate::book::pdf::print(
        &submission.join("print.html"),
        &new_build.join(crate::book::pdf::SUBMISSION_PDF),
        &info(crate::book::pdf::SUBMISSION_SUBJECT),
        job.timeout,
    )?;
    fs::remove_dir_all(&submission)
        .with_context(|| format!("removing {}", submission.display()))?;
    let book_pages = crate::book::pdf::print(
        &new_build.join("print.html"),
        &new_build.join(crate::book::pdf::BOOK_PDF),
        &info(crate::book::pdf::BOOK_SUBJECT),
        job.timeout,
    )?;
    crate::report::print_timing_with(
        "pdf",
        start.elapsed(),
        &format!(
            "{} ({pages} pages), {} ({book_pages} pages)",
            dirs.build()
                .join(crate::book::pdf::SUBMISSION_PDF)
                .display(),
            crate::book::pdf::BOOK_PDF
        ),
    );
    Ok(())
}

/// Builds the book at `root` into `build_dir` with our preprocessor
/// in-process; returns the book's title.
fn build(root: &Path, build_dir: &Path, results: Results, variant: Variant) -> Result<String> {
    let mut book =
        MDBook::load(root).with_context(|| format!("loading the book {}", root.display()))?;
    book.config.build.build_dir = build_dir.to_path_buf();
    if variant == Variant::Submission {
        keep_submission_chapters(&mut book.book)?;
        let mut css: Vec<String> = book
            .config
            .get("output.html.additional-css")?
            .unwrap_or_default();
        css.push(SUBMISSION_CSS.to_string());
        book.config.set("output.html.additional-css", css)?;
        book.config.set("output.html.search.enable", false)?;
    }
    book.with_preprocessor(ReportPreprocessor::with_results(results));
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

/// What a build writes into a book directory, left out of [`copy_sources`].
const BOOK_OUTPUTS: [&str; 3] = ["build", STAGE, GENERATED];

/// Copies a book's sources, not what a build writes, from `from` to `to`.
pub fn copy_sources(from: &Path, to: &Path) -> Result<()> {
    fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let name = entry.file_name();
        if BOOK_OUTPUTS.iter().any(|s| name == *s) {
            continue;
        }
        let target = to.join(&name);
        if entry.file_type()?.is_dir() {
            copy_sources(&entry.path(), &target)?;
        } else {
            fs::copy(entry.path(), &target)
                .with_context(|| format!("copying {}", entry.path().display()))?;
        }
    }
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
        crate::report::stages::run_all(&inputs, &mut out).unwrap();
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
            build(&root, &build_dir, results, variant).unwrap_or_else(|e| panic!("{e:#}"));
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
        let err = build(&root, &root.join("build"), results, Variant::Full).unwrap_err();
        let chain: Vec<String> = err.chain().map(ToString::to_string).collect();
        assert_eq!(chain[0], "chapter `C`", "{chain:?}");
        assert!(
            chain.len() >= 3 && err.root_cause().to_string().contains("`nope`"),
            "{chain:?}"
        );
        fs::remove_dir_all(&root).unwrap();
    }

    /// A book directory with `generated/` and `build/` of run `id`.
    fn published(dir: &Path, id: &str) -> BookDirs {
        let dirs = BookDirs::new(dir);
        for d in [dirs.generated(), dirs.build()] {
            fs::create_dir_all(&d).unwrap();
            fs::write(d.join(RUN_ID_FILE), id).unwrap();
        }
        dirs
    }

    fn ids(dirs: &BookDirs) -> (String, String) {
        let read = |d: PathBuf| fs::read_to_string(d.join(RUN_ID_FILE)).unwrap_or_default();
        (read(dirs.generated()), read(dirs.build()))
    }

    /// Moves `live` to `to`, putting the new run's copy in its place.
    fn swap(live: &Path, to: &Path, id: &str) {
        fs::rename(live, to).unwrap();
        fs::create_dir_all(live).unwrap();
        fs::write(live.join(RUN_ID_FILE), id).unwrap();
    }

    #[test]
    fn recovery_restores_the_old_pair_until_the_journal_commits() {
        let root = std::env::temp_dir().join(format!("xtask-recover-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        // Each state a kill can leave between the steps of a publish.
        for stopped_after in 1..=8 {
            let dirs = published(&root, "old");
            let journal = Journal {
                run: "new".into(),
                had_generated: true,
                had_build: true,
                committed: false,
            };
            fs::create_dir_all(dirs.stage()).unwrap();
            fs::write(dirs.journal(), journal.to_text()).unwrap();
            if stopped_after >= 3 {
                swap(&dirs.generated(), &dirs.generated_old(), "new");
            }
            if stopped_after >= 6 {
                swap(&dirs.build(), &dirs.build_old(), "new");
            }
            if stopped_after >= 8 {
                fs::write(dirs.journal(), format!("{}committed\n", journal.to_text())).unwrap();
            }
            let expected = if stopped_after >= 8 { "new" } else { "old" };
            let outcome = recover(&dirs).unwrap();
            assert_eq!(
                ids(&dirs),
                (expected.into(), expected.into()),
                "after {stopped_after}"
            );
            assert!(!dirs.stage().exists());
            assert_eq!(outcome == Recovery::Completed, stopped_after >= 8);
            assert_eq!(recover(&dirs).unwrap(), Recovery::Nothing, "idempotent");
            fs::remove_dir_all(&root).unwrap();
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

    #[test]
    fn a_first_run_rolled_back_leaves_no_book_and_an_unreadable_journal_moved_nothing() {
        let root = std::env::temp_dir().join(format!("xtask-first-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        let dirs = BookDirs::new(&root);
        fs::create_dir_all(dirs.stage()).unwrap();
        let journal = Journal {
            run: "new".into(),
            had_generated: false,
            had_build: false,
            committed: false,
        };
        fs::write(dirs.journal(), journal.to_text()).unwrap();
        let first = published(&root, "new");
        assert_eq!(recover(&first).unwrap(), Recovery::RolledBack);
        assert!(!first.generated().exists() && !first.build().exists());
        // A torn journal: step 1 had not finished, nothing was moved.
        let dirs = published(&root, "old");
        fs::create_dir_all(dirs.stage()).unwrap();
        fs::write(dirs.journal(), "run ne").unwrap();
        recover(&dirs).unwrap();
        assert_eq!(ids(&dirs), ("old".into(), "old".into()));
        assert_eq!(Journal::parse(&journal.to_text()), Some(journal));
        // A lost journal beside old copies: they are kept, and named.
        let dirs = published(&root, "new");
        fs::create_dir_all(dirs.generated_old()).unwrap();
        let err = format!("{:#}", recover(&dirs).unwrap_err());
        assert!(
            err.contains("generated.old") && err.contains("by hand"),
            "{err}"
        );
        assert!(dirs.generated_old().exists());
        fs::remove_dir_all(&root).unwrap();
    }
}
