//! End-to-end tests of hostile input: data the models cannot use, values
//! that overflow, text that would inject markup, paths as users type them,
//! and messages that point at the problem. Each failure names the file and
//! the cause, exits non-zero and leaves the book untouched; a chapter beyond
//! the homework that cannot run says so in the built book instead.

mod common;

use common::{
    assert_success, book_state, consistent_pair, report, report_with, run, sandbox, stderr, xtask,
};
use std::fs;
use std::path::{Path, PathBuf};

/// A data file's header lines and its rows of tokens.
fn header_and_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap();
    let header = text
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(str::to_string)
        .collect();
    let rows = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The shipped data file: header lines and the twelve rows of tokens.
fn shipped(sb: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    header_and_rows(&sb.join("data/spinbotdata.txt"))
}

/// Writes a data file from header lines and rows.
fn write_data(path: &Path, header: &[String], rows: &[Vec<String>]) {
    let mut text = header.join("\n");
    text.push('\n');
    for row in rows {
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    fs::write(path, text).unwrap();
}

/// Row indices of the data file.
const Q3: usize = 2;
const Q1: usize = 0;
const U1: usize = 9;
const U2: usize = 10;

#[test]
fn the_forward_model_degrades_on_q3_zero_and_the_homework_is_built() {
    let sb = sandbox("q3-zero");
    let (header, rows) = shipped(&sb);
    for token in ["0", "-0", "1e-400"] {
        let mut edited = rows.clone();
        edited[Q3][36] = token.to_string();
        let path = sb.join(format!("q3-{token}.txt"));
        write_data(&path, &header, &edited);
        let out = report(&sb, &path);
        assert_success(&out);
        let err = stderr(&out);
        assert!(
            err.contains(&format!("q3-{token}.txt"))
                && err.contains(
                    "q3 is 0 at sample 37 (t = 0.072 s): the forward model divides by q3²"
                ),
            "{token}: {err}"
        );
        consistent_pair(&sb);
        let chapter = fs::read_to_string(sb.join("book/build/model-comparison.html")).unwrap();
        assert!(
            chapter.contains("Not computed for this build")
                && chapter.contains("q3 is 0 at sample 37"),
            "{token}: the chapter does not say why"
        );
        // The inverse models still run, and the homework's answers are there.
        assert!(chapter.contains("fig-spinbot-models"), "{token}");
        assert!(!chapter.contains("fig-spinbot-forward-1"), "{token}");
        let homework = fs::read_to_string(sb.join("book/build/model-learning.html")).unwrap();
        assert!(homework.contains("fig-spinbot-u1"), "{token}");
        let results: serde_json::Value =
            serde_json::from_slice(&fs::read(sb.join("book/src/generated/results.json")).unwrap())
                .unwrap();
        let reason = results["spinbot"]["forward"]["unavailable"]
            .as_str()
            .unwrap();
        assert!(reason.contains("q3 is 0 at sample 37"), "{reason}");
        assert!(results["spinbot"]["theta"].is_array());
    }
}

/// The sections of Problem 2.1 in `model-learning.html`, a) to g).
const HOMEWORK_SECTIONS: [&str; 7] = [
    "q-2-1-a", "q-2-1-b", "q-2-1-c", "q-2-1-d", "q-2-1-e", "q-2-1-f", "q-2-1-g",
];

/// Writes the first `n` samples of `rows` under `header` to `path`.
fn write_first(path: &Path, header: &[String], rows: &[Vec<String>], n: usize) {
    let cut: Vec<Vec<String>> = rows.iter().map(|r| r[..n].to_vec()).collect();
    write_data(path, header, &cut);
}

/// Builds the book on the first 5, 10, 20 and 30 samples of a file and
/// checks that every answer of 2.1 is there; returns the chapters.
fn short_logs_build(sb: &Path, header: &[String], rows: &[Vec<String>]) -> Vec<String> {
    [5, 10, 20, 30]
        .into_iter()
        .map(|n| {
            let path = sb.join(format!("first-{n}.txt"));
            write_first(&path, header, rows, n);
            let out = report(sb, &path);
            assert_success(&out);
            consistent_pair(sb);
            let chapter = fs::read_to_string(sb.join("book/build/model-learning.html")).unwrap();
            for id in HOMEWORK_SECTIONS {
                assert!(
                    chapter.contains(&format!("id=\"{id}\"")),
                    "{n} samples: no {id}"
                );
            }
            assert!(chapter.contains("fig-spinbot-u1"), "{n} samples");
            chapter
        })
        .collect()
}

#[test]
fn short_logs_build_every_answer_of_the_homework() {
    let sb = sandbox("short-logs");
    let (header, rows) = shipped(&sb);
    let chapters = short_logs_build(&sb, &header, &rows);
    // In its first 30 samples joint 1 of the shipped robot moves one way
    // only: the extended model is not identified, and the chapter says why
    // instead of using its numbers.
    let results: serde_json::Value =
        serde_json::from_slice(&fs::read(sb.join("book/src/generated/results.json")).unwrap())
            .unwrap();
    assert_eq!(results["spinbot"]["samples"], 30);
    assert_eq!(results["spinbot"]["extended_fitted"], false);
    assert!(results["spinbot"]["extended"].is_null());
    assert_eq!(results["spinbot"]["moves_one_way"][0], true);
    let last = chapters.last().unwrap();
    assert!(last.contains("joint 1 moves in one direction only"));
    assert!(!last.contains("The extended model reaches"));
}

#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn short_logs_of_the_course_file_build_every_answer_of_the_homework() {
    let course = std::env::var("RLBOOK_COURSE_DATA").expect("RLBOOK_COURSE_DATA names the file");
    let sb = sandbox("short-course-logs");
    let (header, rows) = header_and_rows(Path::new(&course));
    short_logs_build(&sb, &header, &rows);
}

#[test]
fn q3_zero_at_every_sample_stops_only_what_needs_q3_and_says_so() {
    let sb = sandbox("q3-zero-everywhere");
    let (header, mut rows) = shipped(&sb);
    for v in rows[Q3].iter_mut() {
        *v = "0".to_string();
    }
    let path = sb.join("q3-zero.txt");
    write_data(&path, &header, &rows);
    let out = report(&sb, &path);
    assert_success(&out);
    assert!(stderr(&out).contains("q3-zero.txt"), "{}", stderr(&out));
    consistent_pair(&sb);
    let results: serde_json::Value =
        serde_json::from_slice(&fs::read(sb.join("book/src/generated/results.json")).unwrap())
            .unwrap();
    // u2's feature of m2 holds q3 in every term: the u2 equation says
    // nothing about m2, so the two fits of m2 cannot be compared.
    assert_eq!(results["spinbot"]["m2_in_u2"], false);
    assert_eq!(results["spinbot"]["m2_checkable"], false);
    assert_eq!(results["spinbot"]["m2_inconsistent"], false);
    assert!(results["spinbot"]["m2_from_u2"].is_null());
    let chapter = fs::read_to_string(sb.join("book/build/model-learning.html")).unwrap();
    for id in HOMEWORK_SECTIONS {
        assert!(chapter.contains(&format!("id=\"{id}\"")), "no {id}");
    }
    assert!(chapter.contains("the check cannot be made"));
    assert!(!chapter.contains("disagree on"));
}

#[test]
fn a_constant_torque_builds_with_its_r2_undefined_and_said_so() {
    let sb = sandbox("constant-u2");
    let (header, rows) = shipped(&sb);
    // A subnormal constant squares to 0, like any constant's deviations.
    for (name, value) in [("u2-held", "0.5"), ("u2-subnormal", "1e-310")] {
        let mut edited = rows.clone();
        for v in edited[U2].iter_mut() {
            *v = value.to_string();
        }
        let path = sb.join(format!("{name}.txt"));
        write_data(&path, &header, &edited);
        let out = report(&sb, &path);
        assert_success(&out);
        consistent_pair(&sb);
        let results: serde_json::Value =
            serde_json::from_slice(&fs::read(sb.join("book/src/generated/results.json")).unwrap())
                .unwrap();
        let spinbot = &results["spinbot"];
        assert_eq!(
            spinbot["r2_defined"],
            serde_json::json!([true, false, true]),
            "{name}"
        );
        assert!(spinbot["r2"][1].is_null(), "{name}");
        assert_eq!(spinbot["accuracy_acceptable"], false, "{name}");
        let chapter = fs::read_to_string(sb.join("book/build/model-learning.html")).unwrap();
        for id in HOMEWORK_SECTIONS {
            assert!(chapter.contains(&format!("id=\"{id}\"")), "{name}: no {id}");
        }
        assert!(
            chapter.contains("no variance to explain"),
            "{name}: says why R² is undefined"
        );
        assert!(!chapter.contains("NaN"), "{name}");
    }
}

#[test]
fn data_beyond_what_f64_can_compute_with_fail_clearly() {
    let sb = sandbox("numerics");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);
    let (header, rows) = shipped(&sb);
    let scaled = |factor: f64| -> Vec<Vec<String>> {
        rows.iter()
            .map(|r| {
                r.iter()
                    .map(|t| format!("{:e}", t.parse::<f64>().unwrap() * factor))
                    .collect()
            })
            .collect()
    };
    let mut big_u1 = rows.clone();
    big_u1[U1][5] = "1e300".to_string();
    let mut big_q1 = rows.clone();
    big_q1[Q1][3] = "-1e300".to_string();
    let zeros: Vec<Vec<String>> = rows
        .iter()
        .map(|r| vec!["0".to_string(); r.len()])
        .collect();
    type Case<'a> = (&'a str, Vec<Vec<String>>, &'a [&'a str]);
    let cases: [Case; 5] = [
        ("big-u1", big_u1, &["u1 = 1e300 at sample 6 is too large"]),
        ("big-q1", big_q1, &["q1 = -1e300 at sample 4 is too large"]),
        ("zeros", zeros, &["θ is not identifiable"]),
        (
            "scaled-up",
            scaled(1e150),
            &["at sample 1 is too large", "±1e50"],
        ),
        ("scaled-down", scaled(1e-300), &["θ is not identifiable"]),
    ];
    for (name, edited, expected) in cases {
        let path = sb.join(format!("{name}.txt"));
        write_data(&path, &header, &edited);
        let out = report(&sb, &path);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(&format!("{name}.txt")),
            "{name}: names the file: {err}"
        );
        assert!(
            err.contains("stage `model learning` failed"),
            "{name}: {err}"
        );
        for e in expected {
            assert!(err.contains(e), "{name}: should say `{e}`: {err}");
        }
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(before == book_state(&sb), "{name}: the book changed");
        consistent_pair(&sb);
    }
}

#[test]
fn a_panic_names_its_stage_and_message() {
    let sb = sandbox("panic");
    let data = sb.join("data/spinbotdata.txt");
    let hook = |stage: &str| {
        run(xtask(&sb)
            .args(["report", "--book"])
            .arg(sb.join("book"))
            .arg("--spinbot-data")
            .arg(&data)
            .env("RLBOOK_TEST_PANIC_IN_STAGE", stage))
    };
    let out = hook("dmp");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stage `dmp` failed: an internal error stopped the computation (a panic): RLBOOK_TEST_PANIC_IN_STAGE=dmp (at xtask/src/report/stages.rs:"),
        "{err}"
    );
    assert!(
        !err.contains("thread '"),
        "the panic is reported once: {err}"
    );
    assert!(!sb.join("book/build").exists());
    // Beyond the homework a panic degrades the chapter, whichever it is.
    for (stage, page) in [
        ("model comparison", "model-comparison.html"),
        ("forward model", "model-comparison.html"),
        ("pendulum", "pendulum.html"),
        ("demonstrations", "demonstrations.html"),
        ("bench", "bench.html"),
    ] {
        let out = hook(stage);
        assert_success(&out);
        let chapter = fs::read_to_string(sb.join("book/build").join(page)).unwrap();
        let said = format!("RLBOOK_TEST_PANIC_IN_STAGE={stage}");
        assert!(chapter.contains(&said), "{stage}: {page} does not say why");
        assert!(stderr(&out).contains(&said), "{stage}: {}", stderr(&out));
        consistent_pair(&sb);
    }
}

#[test]
fn messages_point_at_the_byte_the_character_and_the_path() {
    let sb = sandbox("messages");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);
    let (header, rows) = shipped(&sb);
    let line_of_row = |row: usize| header.len() + row + 1;
    let with_first_token = |row: usize, token: &str| {
        let mut edited = rows.clone();
        edited[row][0] = token.to_string();
        edited
    };
    let write = |name: &str, rows: &[Vec<String>]| {
        let path = sb.join(name);
        write_data(&path, &header, rows);
        path
    };
    let mut cases: Vec<(PathBuf, Vec<String>)> = vec![
        (
            write("bom.txt", &with_first_token(3, "\u{feff}1.0")),
            vec![
                format!("bom.txt:{}:1:", line_of_row(3)),
                "[U+FEFF]1.0".into(),
                "byte order mark".into(),
            ],
        ),
        (
            write("nul.txt", &with_first_token(4, "1.0\u{0}")),
            vec!["[U+0000]".into(), "NUL".into()],
        ),
        (
            write("nbsp.txt", &with_first_token(5, "1.0\u{a0}2.0")),
            vec!["[U+00A0]".into(), "no-break space".into()],
        ),
        (
            write("long.txt", &with_first_token(6, &"7".repeat(100_000))),
            vec!["(100000 characters, the first 40 shown)".into()],
        ),
    ];
    let mut bytes = fs::read(sb.join("data/spinbotdata.txt")).unwrap();
    let at = bytes.iter().position(|&b| b == b'\n').unwrap() + 4;
    bytes[at] = 0xFF;
    let latin = sb.join("latin.txt");
    fs::write(&latin, &bytes).unwrap();
    cases.push((latin, vec!["latin.txt:2:4: byte 0xFF is not UTF-8".into()]));
    let dir = sb.join("a-directory.txt");
    fs::create_dir_all(&dir).unwrap();
    cases.push((dir, vec!["a-directory.txt".into()]));

    for (path, expected) in cases {
        let out = report(&sb, &path);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{}: {err}", path.display());
        for e in expected {
            assert!(
                err.contains(&e),
                "{}: should say `{e}`: {err}",
                path.display()
            );
        }
        assert!(
            err.len() < 2000,
            "{}: the message is {} bytes",
            path.display(),
            err.len()
        );
        assert!(
            before == book_state(&sb),
            "{}: the book changed",
            path.display()
        );
    }

    // A file with old-Mac line ends (lone CR) is read as the same data.
    let cr = sb.join("cr.txt");
    let text = fs::read_to_string(sb.join("data/spinbotdata.txt")).unwrap();
    fs::write(&cr, text.replace('\n', "\r")).unwrap();
    assert_success(&report(&sb, &cr));
    let results = fs::read_to_string(sb.join("book/src/generated/results.json")).unwrap();
    assert!(
        results.contains("\"samples\": 100"),
        "CR-only data give 100 samples"
    );
}

#[test]
fn a_missing_book_directory_is_an_error_and_is_not_created() {
    let sb = sandbox("no-book");
    let missing = sb.join("nonexistent");
    let out = run(xtask(&sb)
        .args(["report", "--book"])
        .arg(&missing)
        .arg("--spinbot-data")
        .arg(sb.join("data/spinbotdata.txt")));
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("nonexistent") && err.contains("does not exist"),
        "{err}"
    );
    assert!(!missing.exists(), "--book created the directory");
}

/// The longest a refused input may take to be refused.
const REFUSAL_LIMIT: std::time::Duration = std::time::Duration::from_secs(5);

#[test]
fn books_that_are_not_books_are_refused_before_any_stage_runs() {
    let sb = sandbox("not-a-book");
    let file = sb.join("data/spinbotdata.txt");
    let empty = sb.join("empty");
    fs::create_dir_all(&empty).unwrap();
    for (book, says) in [
        (file.clone(), "is not a directory".to_string()),
        (
            empty.clone(),
            format!("{} is not a book: it has no book.toml", empty.display()),
        ),
        (
            PathBuf::from("/"),
            "/ is not a book: it has no book.toml".to_string(),
        ),
    ] {
        let out = run(xtask(&sb)
            .args(["report", "--book"])
            .arg(&book)
            .arg("--spinbot-data")
            .arg(&file));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(&says), "{}: {err}", book.display());
        assert!(!err.contains("forward model"), "a stage ran: {err}");
    }
    assert_eq!(
        fs::read_dir(&empty).unwrap().count(),
        0,
        "the run wrote into a non-book"
    );
    assert!(!Path::new("/.lock").exists());
}

/// A report on `data` in `sb` fails within [`REFUSAL_LIMIT`], with exit 1
/// and a message that contains `says`.
fn refused_at_once(sb: &Path, data: &Path, says: &str) {
    let start = std::time::Instant::now();
    let out = report(sb, data);
    let err = stderr(&out);
    assert!(
        start.elapsed() < REFUSAL_LIMIT,
        "{says}: {:?}",
        start.elapsed()
    );
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(says), "{err}");
}

#[cfg(unix)]
#[test]
fn endless_and_blocking_inputs_are_refused_at_once_and_block_no_other_run() {
    let sb = sandbox("endless");
    let fifo = sb.join("pipe");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let data = sb.join("data/spinbotdata.txt");
    let cases = [
        (fifo.clone(), "a FIFO (named pipe)"),
        (PathBuf::from("/dev/zero"), "a character device"),
        (PathBuf::from("/dev/urandom"), "a character device"),
    ];
    assert_success(&report(&sb, &data));
    let before = book_state(&sb);
    for (input, kind) in &cases {
        let says = format!(
            "the Spinbot data file {} is {kind}, not a regular file",
            input.display()
        );
        refused_at_once(&sb, input, &says);
        // report.toml as the same kind of file.
        let toml = sb.join("report.toml");
        let _ = fs::remove_file(&toml);
        std::os::unix::fs::symlink(input, &toml).unwrap();
        let says = format!(
            "the settings file {} is {kind}, not a regular file",
            toml.display()
        );
        refused_at_once(&sb, &data, &says);
        fs::remove_file(&toml).unwrap();
    }
    assert_eq!(book_state(&sb), before, "a refused run changed the book");

    // A data file over the limit is refused by its size, without reading it.
    let huge = sb.join("huge.txt");
    fs::File::create(&huge)
        .unwrap()
        .set_len(xtask::report::input::DATA_LIMIT + 1)
        .unwrap();
    refused_at_once(&sb, &huge, "is 1.0 GiB, more than the 1.0 GiB a run reads");
    fs::remove_file(&huge).unwrap();

    // A run held up by nothing: while one waits on a FIFO's writer that never
    // comes (it does not: it is refused), a second run builds the book.
    let blocked = xtask(&sb)
        .args(["report", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(&fifo)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    assert_success(&report(&sb, &data));
    let status = common::wait_bounded(blocked).status;
    assert_eq!(status.code(), Some(1));
}

/// Text that is Markdown, HTML, TeX and a directive at once.
const HOSTILE: &str = "Ada | Lovelace\n# Injected heading `x` $x^2$ {{res meta.crate_version}} <script>alert(1)</script> & ' \"";

#[test]
fn names_and_paths_are_shown_as_written_and_never_run() {
    let sb = sandbox("inject");
    // A path with backticks and a script: a directory "`<script>alert(1)<"
    // holding "script>`.txt".
    let dir = sb.join("`<script>alert(1)<");
    fs::create_dir_all(&dir).unwrap();
    let data = dir.join("script>`.txt");
    fs::copy(sb.join("data/spinbotdata.txt"), &data).unwrap();
    let out = report_with(
        &sb,
        &data,
        &["--name", HOSTILE, "--surname", "$", "--student-id", "{{"],
    );
    assert_success(&out);
    consistent_pair(&sb);
    for page in [
        "index.html",
        "introduction.html",
        "model-learning.html",
        "model-comparison.html",
        "print.html",
    ] {
        let html = fs::read_to_string(sb.join("book/build").join(page)).unwrap();
        assert!(
            !html.contains("<script>alert"),
            "{page} runs the injected script"
        );
        assert!(
            !html.contains("<h1 id=\"injected"),
            "{page} has the injected heading"
        );
        assert!(
            html.contains("&lt;script&gt;alert(1)&lt;/script&gt;"),
            "{page} does not show the text"
        );
    }
    let title = fs::read_to_string(sb.join("book/build/introduction.html")).unwrap();
    let row = title
        .lines()
        .skip_while(|l| !l.contains("<tbody>"))
        .take_while(|l| !l.contains("</tbody>"))
        .collect::<String>();
    assert_eq!(
        row.matches("<td").count(),
        3,
        "the name shifted the cells: {row}"
    );
    assert!(
        row.contains("Ada | Lovelace<br># Injected heading"),
        "{row}"
    );
    assert!(
        row.contains("$x^2$ {{res meta.crate_version}}"),
        "shown as written: {row}"
    );
    // The same name from report.toml: see the path tests.
}

/// `cargo xtask report ARGS`, run in `dir`.
fn xtask_in(dir: &Path, args: &[&str]) -> std::process::Output {
    run(xtask(dir).arg("report").args(args))
}

fn results(ws: &Path) -> serde_json::Value {
    serde_json::from_slice(&fs::read(ws.join("book/src/generated/results.json")).unwrap()).unwrap()
}

#[test]
fn paths_mean_what_the_user_means() {
    let ws = sandbox("paths");
    // From the workspace itself, with no options: its own book, its own data.
    assert_success(&xtask_in(&ws, &[]));
    let on_shipped = results(&ws);
    assert_eq!(on_shipped["spinbot"]["data_file"], "data/spinbotdata.txt");
    assert_eq!(on_shipped["spinbot"]["data_is_shipped"], true);
    let chapter = fs::read_to_string(ws.join("book/build/model-learning.html")).unwrap();
    assert!(
        chapter.contains("the project’s simulated Spinbot data"),
        "{chapter}"
    );

    // A relative --spinbot-data is taken from the caller's directory, not the
    // workspace root: tests/data/spinbotdata.txt here is other data.
    let (header, mut rows) = shipped(&ws);
    rows[U1][0] = "12.5".to_string();
    let tests = ws.join("tests");
    fs::create_dir_all(tests.join("data")).unwrap();
    write_data(&tests.join("data/spinbotdata.txt"), &header, &rows);
    assert_success(&xtask_in(
        &tests,
        &["--spinbot-data", "data/spinbotdata.txt"],
    ));
    let other = results(&ws);
    assert_eq!(other["spinbot"]["data_is_shipped"], false);
    assert_ne!(
        other["spinbot"]["theta"], on_shipped["spinbot"]["theta"],
        "read the root's file"
    );
    // The chapters' wording is chosen by the facts about the file: this one
    // keeps the shipped header, which states the true constants.
    assert_eq!(other["spinbot"]["data_declares_truth"], true);
    let said = |page: &str| fs::read_to_string(ws.join("book/build").join(page)).unwrap();
    let truth = "the Spinbot data file <code>data/spinbotdata.txt</code>, a simulation whose \
                 header states the true constants (not the one the project ships).";
    let html = said("model-learning.html");
    assert!(
        html.contains(truth) && !html.contains("simulated Spinbot data"),
        "{html}"
    );
    // Said once: the introduction leaves the data file to 2.1.
    assert!(!said("introduction.html").contains("This build uses"));
    write_data(&tests.join("data/bare.txt"), &[], &rows);
    assert_success(&xtask_in(&tests, &["--spinbot-data", "data/bare.txt"]));
    assert_eq!(results(&ws)["spinbot"]["data_declares_truth"], false);
    let bare = "<p>This build uses the Spinbot data file <code>data/bare.txt</code>, not the \
                simulation the project ships.</p>";
    assert!(said("model-learning.html").contains(bare));

    // report.toml names the data relative to itself; the option overrides it.
    fs::create_dir_all(ws.join("inputs")).unwrap();
    fs::copy(
        tests.join("data/spinbotdata.txt"),
        ws.join("inputs/mine.txt"),
    )
    .unwrap();
    fs::write(
        ws.join("report.toml"),
        format!("[student]\nname = {HOSTILE:?}\n[data]\nspinbot = \"inputs/mine.txt\"\n"),
    )
    .unwrap();
    assert_success(&xtask_in(&tests, &[]));
    let configured = results(&ws);
    assert_eq!(configured["spinbot"]["data_file"], "inputs/mine.txt");
    assert_eq!(configured["spinbot"]["theta"], other["spinbot"]["theta"]);
    assert_eq!(configured["meta"]["student"]["name"], HOSTILE);
    let chapter = fs::read_to_string(ws.join("book/build/model-learning.html")).unwrap();
    assert!(
        chapter.contains("<code>inputs/mine.txt</code>"),
        "2.1 names the file"
    );
    assert_success(&xtask_in(&ws, &["--spinbot-data", "data/spinbotdata.txt"]));
    assert_eq!(results(&ws)["spinbot"]["data_is_shipped"], true);

    // A bad report.toml is an error naming it.
    fs::write(ws.join("report.toml"), "[data]\nspinbot = 3\n").unwrap();
    let out = xtask_in(&ws, &[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("report.toml"), "{}", stderr(&out));
}
