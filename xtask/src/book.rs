//! Writing the generated files and building the book, all or nothing.
//!
//! The new `generated/` directory replaces the old one and the book is built
//! into a staging directory; only when mdBook succeeds does the new build
//! replace `book/build/`. On any failure the previous generated files are put
//! back and the previous build is never touched.

use crate::preprocess::{GENERATED, ReportPreprocessor};
use anyhow::{Context, Result};
use mdbook_driver::MDBook;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The math stylesheet and fonts shipped in the `pulldown-latex` crate.
const MATH_ASSETS: [(&str, &[u8]); 5] = [
    (
        "styles.css",
        include_bytes!(concat!(env!("PULLDOWN_LATEX_DIR"), "/styles.css")),
    ),
    (
        "font/latinmodern-math.woff2",
        include_bytes!(concat!(
            env!("PULLDOWN_LATEX_DIR"),
            "/font/latinmodern-math.woff2"
        )),
    ),
    (
        "font/lmroman12-regular.woff2",
        include_bytes!(concat!(
            env!("PULLDOWN_LATEX_DIR"),
            "/font/lmroman12-regular.woff2"
        )),
    ),
    (
        "font/lmroman12-bold.woff2",
        include_bytes!(concat!(
            env!("PULLDOWN_LATEX_DIR"),
            "/font/lmroman12-bold.woff2"
        )),
    ),
    (
        "font/lmroman12-italic.woff2",
        include_bytes!(concat!(
            env!("PULLDOWN_LATEX_DIR"),
            "/font/lmroman12-italic.woff2"
        )),
    ),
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
    pub(crate) fn stage(&self) -> PathBuf {
        self.root.join(".stage")
    }
}

/// Writes `files` as the new `generated/` and builds the book with `results`.
///
/// Returns the path of the built `index.html`.
pub fn write_and_build(
    dirs: &BookDirs,
    files: &BTreeMap<String, Vec<u8>>,
    results: Value,
    pdf: Option<&PdfJob>,
) -> Result<PathBuf> {
    let stage = dirs.stage();
    if stage.exists() {
        fs::remove_dir_all(&stage).with_context(|| format!("removing {}", stage.display()))?;
    }
    let new_generated = stage.join("generated.new");
    for (name, bytes) in files {
        let path = new_generated.join(name);
        fs::create_dir_all(path.parent().expect("a file has a directory"))?;
        fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
    }

    let generated = dirs.generated();
    let old_generated = stage.join("generated.old");
    if generated.exists() {
        fs::rename(&generated, &old_generated)
            .with_context(|| format!("moving {} aside", generated.display()))?;
    }
    fs::rename(&new_generated, &generated)
        .with_context(|| format!("putting {} in place", generated.display()))?;

    // mdBook resolves a relative build directory against the book's root.
    let new_build = std::path::absolute(stage.join("build.new"))?;
    let built = build(&dirs.root, &new_build, results.clone(), Variant::Full).and_then(|_| {
        let problems = crate::check::book(&new_build)?;
        if problems.is_empty() {
            if let Some(job) = pdf {
                print_pdfs(dirs, &new_build, results, job)?;
            }
            return Ok(());
        }
        let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
        anyhow::bail!(
            "the built book has {} problem(s):\n{}",
            problems.len(),
            list.join("\n")
        )
    });
    match built {
        Ok(()) => {
            let build = dirs.build();
            if build.exists() {
                fs::rename(&build, stage.join("build.old"))?;
            }
            fs::rename(&new_build, &build)
                .with_context(|| format!("putting {} in place", build.display()))?;
            fs::remove_dir_all(&stage)?;
            Ok(build.join("index.html"))
        }
        Err(e) => {
            // Put the previous generated files back; the previous build was
            // never touched.
            let _ = fs::remove_dir_all(&generated);
            if old_generated.exists() {
                let _ = fs::rename(&old_generated, &generated);
            }
            let _ = fs::remove_dir_all(&stage);
            Err(e)
        }
    }
}

/// Prints the submission (from a book of the homework's chapters built
/// beside the new build, then removed) and the whole book into `new_build`.
fn print_pdfs(dirs: &BookDirs, new_build: &Path, results: Value, job: &PdfJob) -> Result<()> {
    let start = std::time::Instant::now();
    let submission = std::path::absolute(dirs.stage().join("submission"))?;
    let title = build(&dirs.root, &submission, results, Variant::Submission)?;
    let info = |subject: &str| crate::pdf::Info {
        title: title.clone(),
        author: job.author.clone(),
        subject: subject.to_string(),
    };
    let problems = crate::check::book(&submission)?;
    if !problems.is_empty() {
        let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
        anyhow::bail!(
            "the submission has {} problem(s):\n{}",
            problems.len(),
            list.join("\n")
        );
    }
    let pages = crate::pdf::print(
        &submission.join("print.html"),
        &new_build.join(crate::pdf::SUBMISSION_PDF),
        &info(crate::pdf::SUBMISSION_SUBJECT),
        job.timeout,
    )?;
    fs::remove_dir_all(&submission)
        .with_context(|| format!("removing {}", submission.display()))?;
    let book_pages = crate::pdf::print(
        &new_build.join("print.html"),
        &new_build.join(crate::pdf::BOOK_PDF),
        &info(crate::pdf::BOOK_SUBJECT),
        job.timeout,
    )?;
    println!(
        "{:>24}  {:>8.1} ms  {} ({pages} pages), {} ({book_pages} pages)",
        "pdf",
        start.elapsed().as_secs_f64() * 1e3,
        crate::pdf::SUBMISSION_PDF,
        crate::pdf::BOOK_PDF
    );
    Ok(())
}

/// Builds the book at `root` into `build_dir` with our preprocessor
/// in-process; returns the book's title.
fn build(root: &Path, build_dir: &Path, results: Value, variant: Variant) -> Result<String> {
    let mut book =
        MDBook::load(root).with_context(|| format!("loading the book {}", root.display()))?;
    book.config.build.build_dir = build_dir.to_path_buf();
    if variant == Variant::Submission {
        keep_submission_chapters(&mut book.book)?;
        let mut css: Vec<String> = book
            .config
            .get("output.html.additional-css")
            .map_err(|e| anyhow::anyhow!("{e:#}"))?
            .unwrap_or_default();
        css.push(SUBMISSION_CSS.to_string());
        book.config
            .set("output.html.additional-css", css)
            .map_err(|e| anyhow::anyhow!("{e:#}"))?;
        book.config
            .set("output.html.search.enable", false)
            .map_err(|e| anyhow::anyhow!("{e:#}"))?;
    }
    book.with_preprocessor(ReportPreprocessor::with_results(results));
    book.build().map_err(|e| {
        // mdBook's error chain says where; keep all of it.
        anyhow::anyhow!("{e:#}")
    })?;
    Ok(book.config.book.title.clone().unwrap_or_default())
}

/// Keeps the chapters before the first part and those of [`SUBMISSION_PART`].
fn keep_submission_chapters(book: &mut mdbook_preprocessor::book::Book) -> Result<()> {
    use mdbook_preprocessor::book::BookItem;
    let mut part: Option<String> = None;
    let mut found = false;
    book.items.retain(|item| {
        if let BookItem::PartTitle(title) = item {
            part = Some(title.clone());
            found |= title == SUBMISSION_PART;
        }
        match &part {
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
