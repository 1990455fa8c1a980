//! The PDFs of the report, printed by headless Chromium and read back with
//! poppler's `pdftotext` and `pdfinfo` (`.ci/run` installs all three; a
//! missing tool fails the test with the install command).
//!
//! The submission (`report.pdf`) is A4, at most 25 pages, numbered "Page N
//! of M", with an outline, title and author, the homework's answers and
//! nothing else: no equation checks, no chapters beyond the homework. The
//! whole book (`book.pdf`) has every chapter and its checks. In neither does
//! any text reach past the page margins, and no link points at a file.

mod common;

use common::{assert_success, book_state, report, sandbox};
use std::path::Path;
use std::process::Command;

/// The submission's page limit.
const MAX_SUBMISSION_PAGES: usize = 25;
/// The print stylesheet's left and right page margins, mm.
const SIDE_MARGIN_MM: f64 = 16.0;
/// A4 width, pt.
const A4_WIDTH_PT: f64 = 595.28;

fn tool(name: &str) -> String {
    let found = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
        .unwrap_or(false);
    assert!(
        found,
        "`{name}` is not on the PATH: install chromium and poppler-utils \
         (`apt-get install chromium poppler-utils`; .ci/run does)"
    );
    name.to_string()
}

fn run(program: &str, args: &[&str], file: &Path) -> String {
    let out = Command::new(tool(program))
        .args(args)
        .arg(file)
        .arg("-")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{program} failed on {}",
        file.display()
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn info(file: &Path) -> String {
    let out = Command::new(tool("pdfinfo")).arg(file).output().unwrap();
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn info_field<'a>(info: &'a str, key: &str) -> &'a str {
    info.lines()
        .find_map(|l| {
            l.strip_prefix(key)
                .map(|v| v.trim_start_matches(':').trim())
        })
        .unwrap_or_else(|| panic!("pdfinfo has no {key}:\n{info}"))
}

/// The outline's titles: `/Title (…)` or `/Title <FEFF…>` of outline items.
fn outline_titles(pdf: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(pdf);
    let mut titles = Vec::new();
    for object in text
        .split(" obj")
        .filter(|o| o.contains("/Parent") && o.contains("/Dest"))
    {
        let Some(at) = object.find("/Title") else {
            continue;
        };
        let value = object[at + 6..].trim_start();
        if let Some(hex) = value.strip_prefix("<FEFF") {
            let hex = &hex[..hex.find('>').unwrap()];
            let units: Vec<u16> = (0..hex.len() / 4)
                .map(|i| u16::from_str_radix(&hex[4 * i..4 * i + 4], 16).unwrap())
                .collect();
            titles.push(String::from_utf16_lossy(&units));
        } else if let Some(plain) = value.strip_prefix('(') {
            // A literal string ends at the first unescaped `)`.
            let mut title = String::new();
            let mut chars = plain.chars();
            while let Some(c) = chars.next() {
                match c {
                    '\\' => title.extend(chars.next()),
                    ')' => break,
                    c => title.push(c),
                }
            }
            titles.push(title);
        }
    }
    titles
}

/// Words whose box reaches past the side margins, as `page: word`.
fn words_outside_margins(pdf: &Path) -> Vec<String> {
    let html = run("pdftotext", &["-bbox"], pdf);
    let mm = 72.0 / 25.4;
    let (left, right) = (SIDE_MARGIN_MM * mm, A4_WIDTH_PT - SIDE_MARGIN_MM * mm);
    let mut outside = Vec::new();
    for (page, text) in html.split("<page ").skip(1).enumerate() {
        for word in text.split("<word ").skip(1) {
            let attr = |name: &str| -> f64 {
                let at = word.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                word[at..at + word[at..].find('"').unwrap()]
                    .parse()
                    .unwrap()
            };
            if attr("xMin") < left - 1.0 || attr("xMax") > right + 1.0 {
                let text = &word[word.find('>').unwrap() + 1..word.find("</word>").unwrap()];
                outside.push(format!("page {}: {text}", page + 1));
            }
        }
    }
    outside
}

#[test]
fn the_submission_and_the_book_print_whole() {
    let sb = sandbox("pdf");
    let out = common::report_with(
        &sb,
        &sb.join("data/spinbotdata.txt"),
        &[
            "--pdf",
            "--name",
            "Ada",
            "--surname",
            "Lovelace",
            "--student-id",
            "1815",
        ],
    );
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        stdout.lines().filter(|l| l.contains("report.pdf")).count(),
        1,
        "one line names the PDFs: {stdout}"
    );
    let build = sb.join("book/build");
    let (submission, book) = (build.join("report.pdf"), build.join("book.pdf"));

    let meta = info(&submission);
    assert!(info_field(&meta, "Page size").contains("(A4)"), "{meta}");
    assert!(info_field(&meta, "Title").contains("Homework 2"), "{meta}");
    assert_eq!(info_field(&meta, "Author"), "Ada Lovelace, 1815");
    let pages: usize = info_field(&meta, "Pages").parse().unwrap();
    assert!(
        pages <= MAX_SUBMISSION_PAGES,
        "the submission has {pages} pages, more than {MAX_SUBMISSION_PAGES}"
    );

    let text = run("pdftotext", &[], &submission);
    let page_texts: Vec<&str> = text
        .split('\u{c}')
        .filter(|p| !p.trim().is_empty())
        .collect();
    assert_eq!(page_texts.len(), pages);
    for (k, page) in page_texts.iter().enumerate() {
        let footer = format!("Page {} of {pages}", k + 1);
        assert!(page.contains(&footer), "page {} lacks `{footer}`", k + 1);
    }
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(sb.join("book/src/generated/results.json")).unwrap())
            .unwrap();
    // As the chapters print them: `{{res spinbot.g .3}}`, `{{res spinbot.m2 .3}}`.
    for key in ["g", "m2"] {
        let printed = format!("{:.3}", results["spinbot"][key].as_f64().unwrap());
        assert!(
            text.contains(&printed),
            "the submission lacks spinbot.{key} = {printed}"
        );
    }
    assert!(text.contains("Ada") && text.contains("Lovelace") && text.contains("1815"));
    for present in [
        "Problem 2.1",
        "Dynamic Movement Primitives",
        "Probabilistic Movement",
    ] {
        assert!(text.contains(present), "the submission lacks `{present}`");
    }
    for absent in [
        "Check:",
        "better models of the Spinbot",
        "How the cost grows",
    ] {
        assert!(!text.contains(absent), "the submission holds `{absent}`");
    }
    let questions = 16;
    assert_eq!(
        text.matches("Answer.").count(),
        questions,
        "one answer box per question"
    );

    let bytes = std::fs::read(&submission).unwrap();
    let outline = outline_titles(&bytes);
    for title in [
        "Problem 2.1",
        "c) Training on the demonstration",
        "i) Conditioning",
    ] {
        assert!(
            outline.iter().any(|t| t.contains(title)),
            "the outline lacks `{title}`: {outline:?}"
        );
    }
    for (name, file) in [("report.pdf", &submission), ("book.pdf", &book)] {
        let raw = String::from_utf8_lossy(&std::fs::read(file).unwrap()).into_owned();
        assert!(!raw.contains("/URI (file:"), "{name} links to a file");
        let outside = words_outside_margins(file);
        assert!(
            outside.is_empty(),
            "{name}: text past the margins: {outside:?}"
        );
    }

    let book_text = run("pdftotext", &[], &book);
    for heading in [
        "Problem 2.1",
        "better models of the Spinbot",
        "How the demonstrations are made",
        "How the cost grows",
        "Check:",
        "assert!",
    ] {
        assert!(book_text.contains(heading), "the book lacks `{heading}`");
    }
    let book_pages: usize = info_field(&info(&book), "Pages").parse().unwrap();
    assert!(book_pages > pages);

    // A run without PDFs removes them, and says so.
    let again = report(&sb, &sb.join("data/spinbotdata.txt"));
    assert_success(&again);
    assert!(!submission.exists() && !book.exists());
    assert!(String::from_utf8_lossy(&again.stdout).contains("removed report.pdf"));
}

#[test]
fn pdf_without_chromium_says_how_to_install_it_and_keeps_the_book() {
    let sb = sandbox("pdf-missing");
    let data = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &data));
    let before = book_state(&sb);
    let out = common::xtask(&sb)
        .args(["report", "--pdf", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(&data)
        .env("PATH", Path::new("/nonexistent"))
        .env_remove("CHROMIUM")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("needs Chromium") && stderr.contains("apt-get install chromium"),
        "{stderr}"
    );
    assert!(before == book_state(&sb), "the book changed");
}
