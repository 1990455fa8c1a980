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
//! Chromium runs with a fresh profile and every background network feature
//! off, so it loads nothing but the book, and under a timeout.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Names under which Chromium is commonly installed; `CHROMIUM` overrides.
const CANDIDATES: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

/// How long one Chromium run may take by default; `--chromium-timeout` sets it.
pub const DEFAULT_TIMEOUT_SECONDS: u64 = 60;

/// The submission PDF's name in the build directory.
pub const SUBMISSION_PDF: &str = "report.pdf";
/// The whole book's PDF's name in the build directory.
pub const BOOK_PDF: &str = "book.pdf";

/// The subjects the two PDFs give in their metadata.
pub const SUBMISSION_SUBJECT: &str = "Submission: answers to Problems 2.1 and 2.2";
pub const BOOK_SUBJECT: &str = "The whole book: the answers, beyond the homework, appendix";

/// What the PDF's document information says.
#[derive(Debug, Clone, PartialEq)]
pub struct Info {
    pub title: String,
    pub author: String,
    pub subject: String,
}

/// The switches every headless Chromium run of the project takes: no
/// sandbox, GPU or QUIC, and none of the background traffic a first run
/// would start (updates, sync, component downloads), since the machine may
/// have no network. Each run adds a fresh `--user-data-dir`.
pub const CHROMIUM_FLAGS: [&str; 8] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
];

/// Finds a Chromium executable on the `PATH`.
pub fn find_chromium() -> Result<PathBuf> {
    if let Some(path) = std::env::var_os("CHROMIUM") {
        return Ok(PathBuf::from(path));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in CANDIDATES {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return Ok(candidate);
            }
        }
    }
    bail!(
        "--pdf needs Chromium, and none was found on the PATH (looked for {}). \
         Install it, e.g. on Debian or Ubuntu `sudo apt-get install chromium`, \
         or point the CHROMIUM variable at the executable.",
        CANDIDATES.join(", ")
    )
}

/// Prints the HTML page `page` to `pdf`, then writes `info` into it; returns
/// the number of pages.
pub fn print(page: &Path, pdf: &Path, info: &Info, timeout: Duration) -> Result<usize> {
    let chromium = find_chromium()?;
    let page = std::path::absolute(page)?;
    let pdf = std::path::absolute(pdf)?;
    let profile = std::env::temp_dir().join(format!(
        "xtask-chromium-{}-{}",
        std::process::id(),
        pdf.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    ));
    let mut child = Command::new(&chromium)
        .args(CHROMIUM_FLAGS)
        .args(["--no-pdf-header-footer", "--generate-pdf-document-outline"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg(format!("file://{}", page.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("running {}", chromium.display()))?;
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if started.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_dir_all(&profile);
            bail!(
                "{} did not print {} within {} s (raise --chromium-timeout if the machine is slow)",
                chromium.display(),
                page.display(),
                timeout.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = child
        .stderr
        .take()
        .map(|mut e| {
            let mut text = String::new();
            let _ = std::io::Read::read_to_string(&mut e, &mut text);
            text
        })
        .unwrap_or_default();
    let _ = std::fs::remove_dir_all(&profile);
    if !status.success() || !pdf.is_file() {
        bail!(
            "{} could not print {}:\n{stderr}",
            chromium.display(),
            page.display()
        );
    }
    let bytes = std::fs::read(&pdf).with_context(|| format!("reading {}", pdf.display()))?;
    let amended = set_info(&bytes, info)
        .with_context(|| format!("writing the title and author into {}", pdf.display()))?;
    std::fs::write(&pdf, &amended).with_context(|| format!("writing {}", pdf.display()))?;
    page_count(&amended).with_context(|| format!("{} has no page tree", pdf.display()))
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

    /// A minimal one-page PDF with a classic cross-reference table.
    fn tiny_pdf() -> Vec<u8> {
        let objects = [
            "<</Title (old)>>",
            "<</Type /Catalog /Pages 3 0 R>>",
            "<</Type /Pages /Kids [4 0 R] /Count 1>>",
            "<</Type /Page /Parent 3 0 R /MediaBox [0 0 595 842]>>",
        ];
        let mut pdf = b"%PDF-1.4\n".to_vec();
        let mut offsets = Vec::new();
        for (i, o) in objects.iter().enumerate() {
            offsets.push(pdf.len());
            pdf.extend_from_slice(format!("{} 0 obj\n{o}\nendobj\n", i + 1).as_bytes());
        }
        let xref = pdf.len();
        pdf.extend_from_slice(b"xref\n0 5\n0000000000 65535 f \n");
        for o in offsets {
            pdf.extend_from_slice(format!("{o:010} 00000 n \n").as_bytes());
        }
        pdf.extend_from_slice(
            format!("trailer\n<</Size 5\n/Root 2 0 R\n/Info 1 0 R>>\nstartxref\n{xref}\n%%EOF\n")
                .as_bytes(),
        );
        pdf
    }

    #[test]
    fn the_update_points_at_a_new_info_dictionary() {
        let info = Info {
            title: "Robot Learning (HW 2)".into(),
            author: "Jürgen Müller".into(),
            subject: "homework".into(),
        };
        let pdf = tiny_pdf();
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
