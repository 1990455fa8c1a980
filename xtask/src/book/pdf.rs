//! `cargo xtask report --pdf`: the submission and the whole book as PDFs,
//! printed by headless Chromium.
//!
//! The submission (`report.pdf`) is the title page, the question map and the
//! homework's answers, Problems 2.1 and 2.2, without the equation checks:
//! what a student hands in. The whole book (`book.pdf`) has every chapter,
//! the checks opened. Both are A4 with "Page N of M" in the footer (the
//! book's print stylesheet), carry an outline of their headings (Chromium's
//! `--generate-pdf-document-outline`) and the title and author in their
//! metadata, which Chromium does not write: [`set_info`] adds them as an
//! incremental update, the PDF format's own way of amending a file.
//! Chromium runs as [`crate::book::chromium`] runs it: with a fresh profile,
//! every background network feature off, so it loads nothing but the book,
//! in a process group of its own and under a timeout.
//!
//! A print takes seconds, nearly all of them Chromium laying out and
//! drawing the pages (the scripts the pages load cost nothing measurable,
//! and the usual switches for a faster headless Chromium change nothing),
//! so a PDF is printed only when
//! something it is made from changed: [`make`] keeps each PDF in the
//! stages' cache ([`crate::report::cache`], which also tells builds of the
//! code apart) under a key of its [`inputs`] (every file of the built book
//! it prints, the info it stamps and the Chromium executable), and a later
//! run with the same key takes the PDF from there, whatever runs without
//! PDFs came in between. `--recompute` prints anyway.

use crate::book::chromium;
use crate::report::cache::{Cache, Digest, Use};
use crate::report::outputs::Outputs;
use anyhow::{Context, Result};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long one Chromium run may take by default; `--chromium-timeout` sets it.
pub const DEFAULT_TIMEOUT_SECONDS: u64 = 60;

/// The submission PDF's name in the build directory.
pub const SUBMISSION_PDF: &str = "report.pdf";
/// The whole book's PDF's name in the build directory.
pub const BOOK_PDF: &str = "book.pdf";

/// The page of a built book that holds all its chapters, which is printed.
pub const PRINT_PAGE: &str = "print.html";

/// The note on the timing line for a PDF taken from the cache.
pub const KEPT_NOTE: &str = "kept: same pages and info";

/// The subjects the two PDFs give in their metadata.
pub const SUBMISSION_SUBJECT: &str = "Submission: answers to Problems 2.1 and 2.2";
pub const BOOK_SUBJECT: &str = "The whole book: the answers, beyond the homework, appendix";

/// The Chromium switches of a print, after [`chromium::CHROMIUM_FLAGS`].
const PRINT_FLAGS: [&str; 2] = ["--no-pdf-header-footer", "--generate-pdf-document-outline"];

/// What the PDF's document information says.
#[derive(Debug, Clone, PartialEq)]
pub struct Info {
    pub title: String,
    pub author: String,
    pub subject: String,
}

/// One PDF to make.
#[derive(Debug, Clone)]
pub struct Print {
    /// The built book whose page is printed: every file the page may load.
    pub book: PathBuf,
    /// The page, relative to `book`.
    pub page: PathBuf,
    /// Where the PDF goes.
    pub pdf: PathBuf,
    pub info: Info,
}

/// A PDF made by [`make`].
#[derive(Debug, Clone, PartialEq)]
pub struct Printed {
    pub pages: usize,
    /// Taken from the cache, not printed.
    pub kept: bool,
}

/// The digest of what the PDF of `job` is made from beyond the code: the
/// Chromium executable (its path, size and time), the info, the page, and
/// every file of the book but the run ids and the PDFs.
pub fn inputs(job: &Print, chromium: &Path) -> Result<u64> {
    let skipped = [crate::book::publish::RUN_ID_FILE, SUBMISSION_PDF, BOOK_PDF];
    let meta =
        std::fs::metadata(chromium).with_context(|| format!("reading {}", chromium.display()))?;
    let modified = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let mut key = Digest::default()
        .piece(chromium.as_os_str().as_encoded_bytes())
        .piece(&meta.len().to_le_bytes())
        .piece(&modified.to_le_bytes())
        .piece(job.info.title.as_bytes())
        .piece(job.info.author.as_bytes())
        .piece(job.info.subject.as_bytes())
        .piece(job.page.as_os_str().as_encoded_bytes());
    for file in crate::book::check::files(&job.book)? {
        if file
            .file_name()
            .is_some_and(|name| skipped.iter().any(|s| name == *s))
        {
            continue;
        }
        let path = job.book.join(&file);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        key = key.piece(file.as_os_str().as_encoded_bytes()).piece(&bytes);
    }
    Ok(key.finish())
}

/// Makes the PDF of `job`: takes it from the stages' cache when it holds
/// one of the same [`inputs`] and `cache` says to load, else prints it
/// with [`print`] (its profile in `scratch`) and keeps it there. A cache
/// that cannot be read or written only costs the next run a print.
pub fn make(
    chromium: &Path,
    job: &Print,
    cache: Use,
    scratch: &Path,
    timeout: Duration,
) -> Result<Printed> {
    let name = job
        .pdf
        .file_name()
        .context("a PDF has a file name")?
        .to_string_lossy()
        .into_owned();
    let entry = match cache {
        Use::Off => None,
        _ => match Cache::of_this_exe() {
            Ok(cache) => {
                let key = cache.key(
                    &format!("pdf {name}"),
                    &[&inputs(job, chromium)?.to_le_bytes()],
                );
                Some((cache, key))
            }
            Err(e) => {
                eprintln!("note: {name} is not kept for the next run: {e:#}");
                None
            }
        },
    };
    let loaded = entry
        .as_ref()
        .filter(|_| cache == Use::LoadAndStore)
        .and_then(|(cache, key)| cache.load(key))
        .and_then(|outputs| outputs.files().get(&name).cloned());
    let (bytes, kept) = match loaded {
        Some(bytes) => {
            std::fs::write(&job.pdf, &bytes)
                .with_context(|| format!("writing {}", job.pdf.display()))?;
            (bytes, true)
        }
        None => {
            let bytes = print(chromium, job, scratch, timeout)?;
            if let Some((cache, key)) = &entry {
                let mut outputs = Outputs::default();
                outputs.file(&name, bytes.clone());
                if let Err(e) = cache.store(key, &outputs) {
                    eprintln!("note: {name} is not kept for the next run: {e:#}");
                }
            }
            (bytes, false)
        }
    };
    let pages =
        page_count(&bytes).with_context(|| format!("{} has no page tree", job.pdf.display()))?;
    Ok(Printed { pages, kept })
}

/// Prints the page of `job` to its PDF with `chromium`, its profile in
/// `scratch`, then writes the info into it; returns the PDF's bytes.
pub fn print(chromium: &Path, job: &Print, scratch: &Path, timeout: Duration) -> Result<Vec<u8>> {
    let page = std::path::absolute(job.book.join(&job.page))?;
    let pdf = std::path::absolute(&job.pdf)?;
    let mut args: Vec<OsString> = PRINT_FLAGS.iter().map(OsString::from).collect();
    args.push(format!("--print-to-pdf={}", pdf.display()).into());
    args.push(format!("file://{}", page.display()).into());
    chromium::run(chromium, &args, scratch, timeout).with_context(|| {
        format!(
            "printing {}",
            pdf.file_name().unwrap_or_default().to_string_lossy()
        )
    })?;
    let bytes = std::fs::read(&pdf).with_context(|| {
        format!(
            "{} printed no PDF of {} at {}",
            chromium.display(),
            page.display(),
            pdf.display()
        )
    })?;
    let amended = set_info(&bytes, &job.info)
        .with_context(|| format!("writing the title and author into {}", pdf.display()))?;
    std::fs::write(&pdf, &amended).with_context(|| format!("writing {}", pdf.display()))?;
    Ok(amended)
}

/// A PDF text string: ASCII in parentheses (with `\`, `(` and `)` escaped),
/// anything else as UTF-16BE with a byte-order mark, in hex.
fn pdf_string(text: &str) -> String {
    if text.chars().all(|c| (' '..='~').contains(&c)) {
        let escaped = text
            .replace('\\', "\\\\")
            .replace('(', "\\(")
            .replace(')', "\\)");
        format!("({escaped})")
    } else {
        let mut hex = String::from("<FEFF");
        for unit in text.encode_utf16() {
            hex.push_str(&format!("{unit:04X}"));
        }
        hex.push('>');
        hex
    }
}

/// The value after the last `key` in `text`, up to the next delimiter.
fn last_value<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let at = text.rfind(key)? + key.len();
    let rest = text[at..].trim_start();
    let end = rest.find(|c: char| c.is_whitespace() || "/>[".contains(c))?;
    Some(&rest[..end])
}

/// Appends an incremental update to the PDF `bytes` that replaces its
/// document information dictionary with one holding `info`: a new object,
/// a cross-reference section for it, and a trailer pointing at the previous
/// one (`/Prev`), as PDF 1.7 § 7.5.6 describes.
pub fn set_info(bytes: &[u8], info: &Info) -> Result<Vec<u8>> {
    // The trailer and startxref sit in the file's last kilobytes.
    let tail_start = bytes.len().saturating_sub(4096);
    let tail = String::from_utf8_lossy(&bytes[tail_start..]);
    let startxref: usize = last_value(&tail, "startxref")
        .and_then(|v| v.parse().ok())
        .context("no `startxref` at the end of the file")?;
    let trailer = &tail[tail.rfind("trailer").context("no trailer")?..];
    let size: usize = last_value(trailer, "/Size")
        .and_then(|v| v.parse().ok())
        .context("the trailer has no /Size")?;
    let root = {
        let at = trailer.find("/Root").context("the trailer has no /Root")? + 5;
        let rest = trailer[at..].trim_start();
        let end = rest.find('R').context("malformed /Root")? + 1;
        rest[..end].to_string()
    };
    let object = size;
    let mut out = bytes.to_vec();
    if !out.ends_with(b"\n") {
        out.push(b'\n');
    }
    let offset = out.len();
    out.extend_from_slice(
        format!(
            "{object} 0 obj\n<</Title {}\n/Author {}\n/Subject {}\n/Producer (Skia/PDF, \
             document information by cargo xtask)>>\nendobj\n",
            pdf_string(&info.title),
            pdf_string(&info.author),
            pdf_string(&info.subject)
        )
        .as_bytes(),
    );
    let xref = out.len();
    out.extend_from_slice(
        format!(
            "xref\n{object} 1\n{offset:010} 00000 n \ntrailer\n<</Size {}\n/Root {root}\n\
             /Info {object} 0 R\n/Prev {startxref}>>\nstartxref\n{xref}\n%%EOF\n",
            object + 1
        )
        .as_bytes(),
    );
    Ok(out)
}

/// The number of pages: the largest `/Count` of a `/Type /Pages` node (the root).
pub fn page_count(bytes: &[u8]) -> Option<usize> {
    let text = String::from_utf8_lossy(bytes);
    text.match_indices("/Type /Pages")
        .filter_map(|(at, _)| {
            let object_start = text[..at].rfind("obj")?;
            let object_end = at + text[at..].find("endobj")?;
            last_value(&text[object_start..object_end], "/Count")?
                .parse()
                .ok()
        })
        .max()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_update_points_at_a_new_info_dictionary() {
        let info = Info {
            title: "Robot Learning (HW 2)".into(),
            author: "Jürgen Müller".into(),
            subject: "homework".into(),
        };
        let pdf = crate::testing::tiny_pdf(Some("old"));
        let amended = set_info(&pdf, &info).unwrap();
        assert!(amended.starts_with(&pdf));
        let tail = String::from_utf8_lossy(&amended[pdf.len()..]);
        assert!(
            tail.starts_with("5 0 obj\n<</Title (Robot Learning \\(HW 2\\))"),
            "{tail}"
        );
        // "Jü…" as UTF-16BE: J = 004A, ü = 00FC.
        assert!(tail.contains("/Author <FEFF004A00FC"), "{tail}");
        assert!(tail.contains("/Info 5 0 R\n/Prev "), "{tail}");
        assert!(tail.contains("/Root 2 0 R"), "{tail}");
        // The new xref entry gives the object's true offset.
        let offset: usize = tail.split("xref\n5 1\n").nth(1).unwrap()[..10]
            .parse()
            .unwrap();
        assert!(amended[offset..].starts_with(b"5 0 obj"));
        assert_eq!(page_count(&amended), Some(1));
        assert!(set_info(b"not a pdf", &info).is_err());
    }

    #[test]
    fn strings_escape_or_go_to_utf16() {
        assert_eq!(pdf_string("a(b)\\"), "(a\\(b\\)\\\\)");
        assert_eq!(pdf_string("π"), "<FEFF03C0>");
    }
}
