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

/// The PDF's name in the build directory.
pub const PDF: &str = "report.pdf";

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
    pdf: bool,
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
    let built = build(&dirs.root, &new_build, results).and_then(|()| {
        let problems = crate::check::book(&new_build)?;
        if problems.is_empty() {
            if pdf {
                crate::stage("pdf", || {
                    crate::pdf::print(&new_build, &new_build.join(PDF))
                })?;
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

/// Builds the book at `root` into `build_dir` with our preprocessor in-process.
fn build(root: &Path, build_dir: &Path, results: Value) -> Result<()> {
    let mut book =
        MDBook::load(root).with_context(|| format!("loading the book {}", root.display()))?;
    book.config.build.build_dir = build_dir.to_path_buf();
    book.with_preprocessor(ReportPreprocessor::with_results(results));
    book.build().map_err(|e| {
        // mdBook's error chain says where; keep all of it.
        anyhow::anyhow!("{e:#}")
    })?;
    Ok(())
}
