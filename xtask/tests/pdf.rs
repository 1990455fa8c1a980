//! The PDFs of the report, printed by headless Chromium and read back with
//! poppler's `pdftotext` and `pdfinfo` (`.ci/run` installs all three; a
//! missing tool fails the test with the install command). The tests that
//! need them are ignored unless asked for (`--include-ignored`).
//!
//! The submission (`report.pdf`) is A4, at most 25 pages, numbered "Page N
//! of M", with an outline, title and author, the homework's answers and
//! nothing else: no equation checks, no chapters beyond the homework. The
//! whole book (`book.pdf`) has every chapter and its checks. In neither does
//! any text reach past the page margins, and no link points at a file.
//!
//! The browser as a child process is tested with fake browsers, shell
//! scripts that `CHROMIUM` names: a missing one, one that fails noisily,
//! one that hangs until the run is stopped, and one that "prints" a fixed
//! PDF and logs its prints, for the PDFs that the cache keeps.

mod common;

use common::{assert_success, book_state, report, report_with, sandbox, stderr};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};
use xtask::book::chromium::{CANDIDATES, CHROMIUM_VARIABLE};
use xtask::book::pdf::{BOOK_PDF, KEPT_NOTE, SUBMISSION_PDF};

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
#[ignore = "needs Chromium and poppler-utils (.ci/run installs them)"]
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

/// What a submission built on the course's recording must not print: a
/// section about a simulation's truth, a build instruction, a pointer to a
/// part it leaves out.
const NOT_IN_A_STANDALONE_SUBMISSION: [&str; 6] = [
    "What the simulation knows",
    "report.toml",
    "--spinbot-data",
    "The chapter",
    "appendix",
    "cargo xtask",
];

#[test]
#[ignore = "needs the course's spinbotdata.txt (RLBOOK_COURSE_DATA), Chromium and poppler-utils"]
fn the_submission_on_the_course_file_stands_alone() {
    let course = std::env::var("RLBOOK_COURSE_DATA").expect("RLBOOK_COURSE_DATA names the file");
    let sb = sandbox("pdf-course");
    assert_success(&common::report_with(&sb, Path::new(&course), &["--pdf"]));
    let submission = sb.join("book/build").join(SUBMISSION_PDF);
    assert_eq!(
        info_field(&info(&submission), "Author"),
        "",
        "no name is configured"
    );
    let text = run("pdftotext", &[], &submission);
    for absent in NOT_IN_A_STANDALONE_SUBMISSION {
        assert!(!text.contains(absent), "the submission holds `{absent}`");
    }
    // No local path: the data file is named by its file name alone.
    let name = Path::new(&course).file_name().unwrap().to_string_lossy();
    assert!(text.contains(&*name), "the submission does not name {name}");
    let dir = Path::new(&course).parent().unwrap().to_string_lossy();
    assert!(
        !text.contains(&*dir),
        "the submission prints the path {dir}"
    );
    assert!(
        !text.contains(&*sb.to_string_lossy()),
        "the submission prints the sandbox's path"
    );
}

/// How many browsers a run with PDFs runs at once: the submission's and
/// the whole book's.
const PRINTS_AT_ONCE: usize = 2;

/// How long a run may take to stop after SIGTERM during a print: the
/// browsers are killed at once, the staged run removed.
const STOP_LIMIT: Duration = Duration::from_millis(1500);

/// Writes the fake browser `body` (a shell script) into the sandbox.
fn fake_browser(sb: &Path, body: &str) -> PathBuf {
    let path = sb.join("fake-chromium");
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

/// The shell lines that set `out` to the file of `--print-to-pdf=…`.
const PDF_ARGUMENT: &str =
    r#"for a in "$@"; do case "$a" in --print-to-pdf=*) out="${a#--print-to-pdf=}";; esac; done"#;

/// `cargo xtask report --pdf` on the sandbox with the browser `chromium`.
fn report_pdf(sb: &Path, chromium: &Path, extra: &[&str]) -> Output {
    let mut command = common::xtask(sb);
    command
        .args(["report", "--pdf", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(sb.join("data/spinbotdata.txt"))
        .args(extra)
        .env(CHROMIUM_VARIABLE, chromium);
    common::run(&mut command)
}

/// How long a killed process may take to die (it dies when it is next
/// scheduled).
const DYING: Duration = Duration::from_secs(1);

/// Whether process `pid` ends within [`DYING`].
fn ends(pid: &str) -> bool {
    xtask::testing::process_ends(pid, DYING)
}

/// Whether standard output has a stage's timing line (`NAME  1.0 ms`).
fn ran_a_stage(out: &Output) -> bool {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.trim_end().ends_with(" ms") || l.contains(" ms  "))
}

/// Checks that a `--pdf` run without a browser failed before any stage ran,
/// naming the browsers it looked for, with the book as it was
/// (`book_kept`); returns its standard error for the caller's checks.
fn refused_before_any_stage(out: &Output, book_kept: bool) -> String {
    assert!(!out.status.success());
    let err = stderr(out);
    assert!(err.contains(&CANDIDATES.join(", ")), "{err}");
    assert!(
        !ran_a_stage(out),
        "a stage ran before the browser was looked for"
    );
    assert!(book_kept, "the book changed");
    err
}

#[test]
fn pdf_without_chromium_says_how_to_install_it_and_keeps_the_book() {
    let sb = sandbox("pdf-missing");
    let data = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &data));
    let before = book_state(&sb);
    let out = common::run(
        common::xtask(&sb)
            .args(["report", "--pdf", "--book"])
            .arg(sb.join("book"))
            .arg("--spinbot-data")
            .arg(&data)
            .env("PATH", Path::new("/nonexistent"))
            .env_remove(CHROMIUM_VARIABLE),
    );
    let err = refused_before_any_stage(&out, before == book_state(&sb));
    assert!(
        err.contains("needs Chromium") && err.contains("apt-get install chromium"),
        "{err}"
    );
}

#[test]
fn a_chromium_variable_naming_nothing_fails_before_any_stage_runs() {
    let sb = sandbox("pdf-nonexistent");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);
    let out = report_pdf(&sb, Path::new("/nonexistent"), &[]);
    let err = refused_before_any_stage(&out, before == book_state(&sb));
    assert!(
        err.contains(&format!("{CHROMIUM_VARIABLE}=/nonexistent")),
        "{err}"
    );
}

#[test]
fn a_browser_that_fails_noisily_fails_the_run_with_its_last_words_at_once() {
    let sb = sandbox("pdf-noisy");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);
    // 300 KB on standard error, then the cause, then exit 1.
    let browser = fake_browser(
        &sb,
        "i=0; while [ $i -lt 3000 ]; do printf '%0100d\\n' $i >&2; i=$((i+1)); done\n\
         echo 'fatal: no display for the printer' >&2\nexit 1",
    );
    let timeout = 60;
    let start = Instant::now();
    let out = report_pdf(&sb, &browser, &["--chromium-timeout", &timeout.to_string()]);
    let took = start.elapsed();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("fatal: no display for the printer"), "{err}");
    assert!(err.contains("exit status: 1"), "{err}");
    assert!(
        !err.contains("did not finish"),
        "reported as a timeout: {err}"
    );
    assert!(
        err.len() < 16 * 1024,
        "the error is not bounded: {} bytes",
        err.len()
    );
    assert!(
        took < Duration::from_secs(timeout / 2),
        "the run took {took:?}: it waited for the timeout"
    );
    assert!(before == book_state(&sb), "the book changed");
}

#[test]
fn sigterm_during_a_print_stops_the_browsers_and_keeps_the_book() {
    let sb = sandbox("pdf-sigterm");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);
    let pids = sb.join("pids");
    std::fs::create_dir_all(&pids).unwrap();
    // Each print (a process group of its own: $$ leads it) forks a child,
    // writes both ids, and waits.
    let browser = fake_browser(
        &sb,
        &format!(
            "sleep 1000 &\necho \"$$ $!\" > {dir}/tmp.$$\nmv {dir}/tmp.$$ {dir}/$$\nwait",
            dir = pids.display()
        ),
    );
    let child = common::xtask(&sb)
        .args(["report", "--pdf", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(sb.join("data/spinbotdata.txt"))
        .env(CHROMIUM_VARIABLE, &browser)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The browsers that run at once have started.
    let started = || -> Vec<PathBuf> {
        std::fs::read_dir(&pids)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| !p.to_string_lossy().contains("tmp."))
            .collect()
    };
    let waiting = Instant::now();
    while started().len() < PRINTS_AT_ONCE {
        assert!(
            waiting.elapsed() < common::RUN_LIMIT,
            "the prints did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let signalled = Instant::now();
    Command::new("kill")
        .args(["-TERM".to_string(), child.id().to_string()])
        .status()
        .unwrap();
    let out = common::wait_bounded(child);
    let took = signalled.elapsed();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(took < STOP_LIMIT, "the run took {took:?} to stop: {err}");
    assert!(
        err.contains("the book is as it was before this run"),
        "{err}"
    );
    for file in started() {
        let ids = std::fs::read_to_string(&file).unwrap();
        for pid in ids.split_whitespace() {
            assert!(ends(pid), "process {pid} of a browser's group lives on");
        }
    }
    assert!(before == book_state(&sb), "the book changed");
}

#[test]
fn a_pdf_is_printed_again_only_when_its_pages_or_info_change() {
    let sb = sandbox("pdf-kept");
    let template = sb.join("tiny.pdf");
    std::fs::write(&template, xtask::testing::tiny_pdf(None)).unwrap();
    let log = sb.join("prints.log");
    // "Prints" the fixed PDF, and logs which PDF it printed.
    let browser = fake_browser(
        &sb,
        &format!(
            "{PDF_ARGUMENT}\nbasename \"$out\" >> {log}\ncp {template} \"$out\"",
            log = log.display(),
            template = template.display()
        ),
    );
    let build = sb.join("book/build");
    let prints = || -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_to_string(&log)
            .unwrap_or_default()
            .lines()
            .map(String::from)
            .collect();
        names.sort();
        std::fs::remove_file(&log).ok();
        names
    };
    let kept = |out: &Output| {
        String::from_utf8_lossy(&out.stdout)
            .matches(KEPT_NOTE)
            .count()
    };
    let both = vec![BOOK_PDF.to_string(), SUBMISSION_PDF.to_string()];

    let first = report_pdf(&sb, &browser, &[]);
    assert_success(&first);
    assert_eq!(prints(), both, "the first run prints both");
    assert_eq!(kept(&first), 0);
    let pdfs = |dir: &Path| {
        (
            std::fs::read(dir.join(SUBMISSION_PDF)).unwrap(),
            std::fs::read(dir.join(BOOK_PDF)).unwrap(),
        )
    };
    let printed = pdfs(&build);
    assert!(String::from_utf8_lossy(&printed.0).contains("/Subject (Submission"));

    // The same book again: both taken over, the same bytes.
    let again = report_pdf(&sb, &browser, &[]);
    assert_success(&again);
    assert_eq!(
        prints(),
        Vec::<String>::new(),
        "an unchanged book was printed again"
    );
    assert_eq!(
        kept(&again),
        2,
        "{}",
        String::from_utf8_lossy(&again.stdout)
    );
    assert!(pdfs(&build) == printed, "the kept PDFs differ");

    // Another author is other info (and another title page) in both.
    let renamed = report_pdf(&sb, &browser, &["--name", "Grace"]);
    assert_success(&renamed);
    assert_eq!(prints(), both, "new info, yet not printed again");

    // A chapter beyond the homework: only the whole book changes.
    let chapter = sb.join("book/src/demonstrations.md");
    let mut text = std::fs::read_to_string(&chapter).unwrap();
    text.push_str("\nOne sentence more.\n");
    std::fs::write(&chapter, text).unwrap();
    assert_success(&report_pdf(&sb, &browser, &["--name", "Grace"]));
    assert_eq!(
        prints(),
        vec![BOOK_PDF.to_string()],
        "only the whole book changed"
    );

    // --recompute prints both, whatever the published book holds.
    assert_success(&report_pdf(
        &sb,
        &browser,
        &["--name", "Grace", "--recompute"],
    ));
    assert_eq!(prints(), both, "--recompute did not print again");

    // A run without PDFs in between removes them from the book, not from
    // the cache: the next run with PDFs takes them from there.
    let plain = report_with(&sb, &sb.join("data/spinbotdata.txt"), &["--name", "Grace"]);
    assert_success(&plain);
    assert!(!build.join(SUBMISSION_PDF).exists());
    let back = report_pdf(&sb, &browser, &["--name", "Grace"]);
    assert_success(&back);
    assert_eq!(
        prints(),
        Vec::<String>::new(),
        "printed again after a run without PDFs"
    );
    assert_eq!(kept(&back), 2);
}
