//! The book: the chapters' sources turned into the published pages.
//!
//! [`preprocess`] is the book's mdBook preprocessor: it resolves the
//! chapters' [`directive`]s ([`placeholders`] for numbers, figures, tables,
//! [`cite`] for citations), renders their LaTeX as MathML ([`math`]) and
//! [`escape`]s what comes from outside. [`check`] reads the built pages
//! before they replace the old ones, [`publish`] builds and publishes the
//! book as one unit, [`lock`] keeps one run per book, and [`pdf`] prints
//! the submission and the whole book with the headless Chromium that
//! [`chromium`] finds and runs.

pub mod check;
pub mod chromium;
pub mod cite;
pub mod directive;
pub mod escape;
pub mod lock;
pub mod math;
pub mod pdf;
pub mod placeholders;
pub mod preprocess;
pub mod publish;

use anyhow::{Result, bail};

/// `cargo xtask mdbook-preprocessor`: the preprocessor as the mdBook CLI
/// runs it. With `supports = Some(RENDERER)` it answers whether it
/// supports that renderer; otherwise it reads mdBook's JSON on standard
/// input and writes the processed book to standard output.
pub fn run_as_mdbook_preprocessor(supports: Option<&str>) -> Result<()> {
    use mdbook_preprocessor::Preprocessor;
    let pre = preprocess::BookPreprocessor::from_disk();
    if let Some(renderer) = supports {
        if pre.supports_renderer(renderer)? {
            return Ok(());
        }
        bail!("renderer `{renderer}` is not supported");
    }
    // mdBook's errors are anyhow's, and keep their chain.
    let (ctx, book) = mdbook_preprocessor::parse_input(std::io::stdin())?;
    let book = pre.run(&ctx, book)?;
    serde_json::to_writer(std::io::stdout(), &book)?;
    Ok(())
}
