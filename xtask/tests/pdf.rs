//! The PDF of the report: printed by headless Chromium, it holds the numbers
//! the book states and at least one page per chapter. Skipped (with a note)
//! where Chromium or `pdftotext` is not installed; `.ci/run` installs both.

mod common;

use common::{assert_success, book_state, report, sandbox};
use std::path::Path;
use std::process::Command;

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
        .unwrap_or(false)
}

#[test]
fn pdf_holds_the_computed_values_and_every_chapter() {
    if !on_path("chromium") || !on_path("pdftotext") {
        eprintln!("note: chromium or pdftotext missing, PDF test skipped (.ci/run installs them)");
        return;
    }
    let sb = sandbox("pdf");
    let out = common::report_with(&sb, &sb.join("data/spinbotdata.txt"), &["--pdf"]);
    assert_success(&out);
    let pdf = sb.join("book/build/report.pdf");
    let text = Command::new("pdftotext")
        .arg(&pdf)
        .arg("-")
        .output()
        .unwrap();
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);

    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(sb.join("book/src/generated/results.json")).unwrap())
            .unwrap();
    // As the chapters print them: `{{res spinbot.g .3}}`, `{{res spinbot.m2 .3}}`.
    for key in ["g", "m2"] {
        let printed = format!("{:.3}", results["spinbot"][key].as_f64().unwrap());
        assert!(
            text.contains(&printed),
            "the PDF lacks spinbot.{key} = {printed}"
        );
    }
    for heading in [
        "Problem 2.1",
        "Dynamic Movement Primitives",
        "Probabilistic Movement Primitives",
        "How the demonstrations are made",
        "Figure 1.",
    ] {
        assert!(text.contains(heading), "the PDF lacks `{heading}`");
    }
    let pages = text.matches('\u{c}').count();
    let chapters = std::fs::read_to_string(sb.join("book/src/SUMMARY.md"))
        .unwrap()
        .matches(".md)")
        .count();
    assert!(pages >= chapters, "{pages} pages for {chapters} chapters");
}

#[test]
fn pdf_without_chromium_says_how_to_install_it_and_keeps_the_book() {
    let sb = sandbox("pdf-missing");
    let data = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &data));
    let before = book_state(&sb);
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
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
