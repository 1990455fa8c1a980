//! End-to-end tests of `cargo xtask report`: reproducible output (apart
//! from each run's id), computed or kept from an earlier run, and bad input that fails with a clear error while
//! leaving the previous book intact.

mod common;

use common::{
    assert_success, book_content, book_state, loaded_stages, report, report_with, sandbox,
};
use std::fs;
use std::path::Path;

/// The stages whose outputs a run keeps for the next, in timing-line order
/// (`bench` and `meta` are computed on every run).
const KEPT_STAGES: [&str; 7] = [
    "model learning",
    "model comparison",
    "forward model",
    "dmp",
    "promp",
    "pendulum",
    "demonstrations",
];

/// The Spinbot stages, which the data file's bytes are an input of.
const DATA_STAGES: [&str; 3] = ["model learning", "model comparison", "forward model"];

/// Asserts that two book states hold the same files with the same bytes.
fn assert_same_book(before: &common::BookFiles, after: &common::BookFiles, what: &str) {
    for (dir, b, a) in [
        ("build", &before.0, &after.0),
        ("generated", &before.1, &after.1),
    ] {
        assert_eq!(
            b.keys().collect::<Vec<_>>(),
            a.keys().collect::<Vec<_>>(),
            "{what}: the files of {dir}/ differ"
        );
        for (path, bytes) in b {
            assert!(
                a[path] == *bytes,
                "{what}: {dir}/{} differs",
                path.display()
            );
        }
    }
}

#[test]
fn runs_give_byte_identical_books_whether_stages_are_computed_or_kept() {
    let sb = sandbox("identical");
    let data = sb.join("data/spinbotdata.txt");
    let first = report(&sb, &data);
    assert_success(&first);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        stdout.contains("book/build/index.html"),
        "last line names the book: {stdout}"
    );
    assert_eq!(loaded_stages(&first), Vec::<String>::new(), "{stdout}");
    let before = book_content(&sb);
    assert!(before.0.contains_key(Path::new("index.html")));
    assert!(before.0.contains_key(Path::new("print.html")));
    assert!(before.1.contains_key(Path::new("results.json")));

    let kept = report(&sb, &data);
    assert_success(&kept);
    assert_eq!(loaded_stages(&kept), KEPT_STAGES);
    assert_same_book(&before, &book_content(&sb), "kept outputs");

    let recomputed = report_with(&sb, &data, &["--recompute"]);
    assert_success(&recomputed);
    assert_eq!(loaded_stages(&recomputed), Vec::<String>::new());
    assert_same_book(&before, &book_content(&sb), "computed again");
}

#[test]
fn a_stage_that_is_never_kept_is_computed_beside_kept_ones() {
    // The student's name reaches the book through `meta`, which is computed
    // on every run: a new name shows while the other stages are loaded.
    const NAME: &str = "Ada Kept-Beside";
    let sb = sandbox("never-kept");
    let data = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &data));
    let named = report_with(&sb, &data, &["--name", NAME]);
    assert_success(&named);
    assert_eq!(loaded_stages(&named), KEPT_STAGES);
    let (build, generated) = book_content(&sb);
    for (file, bytes) in [
        ("results.json", &generated[Path::new("results.json")]),
        ("index.html", &build[Path::new("index.html")]),
    ] {
        assert!(
            String::from_utf8_lossy(bytes).contains(NAME),
            "{file} lacks the new name"
        );
    }
}

#[test]
fn a_new_data_file_recomputes_its_stages_and_a_damaged_entry_is_recomputed() {
    let sb = sandbox("kept");
    let shipped = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &shipped));
    // The same samples with one more comment line: other bytes, same numbers.
    let edited = sb.join("edited.txt");
    let mut text = b"# an edited copy\n".to_vec();
    text.extend(fs::read(&shipped).unwrap());
    fs::write(&edited, text).unwrap();
    let out = report(&sb, &edited);
    assert_success(&out);
    let others: Vec<&str> = KEPT_STAGES
        .into_iter()
        .filter(|s| !DATA_STAGES.contains(s))
        .collect();
    assert_eq!(loaded_stages(&out), others);
    let before = book_content(&sb);

    // Every entry cut in half (a full disk, an edit): each is recomputed,
    // and the book is the same.
    for entry in fs::read_dir(sb.join(common::CACHE)).unwrap() {
        let path = entry.unwrap().path();
        let bytes = fs::read(&path).unwrap();
        fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    }
    let out = report(&sb, &edited);
    assert_success(&out);
    assert_eq!(loaded_stages(&out), Vec::<String>::new());
    assert_same_book(&before, &book_content(&sb), "after damaged entries");
    // That run stored whole entries again.
    let out = report(&sb, &edited);
    assert_success(&out);
    assert_eq!(loaded_stages(&out), KEPT_STAGES);
    assert_same_book(&before, &book_content(&sb), "kept again");
}

#[test]
fn bad_data_files_fail_clearly_and_leave_the_book_untouched() {
    let sb = sandbox("bad-input");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));
    let before = book_state(&sb);

    let good = fs::read_to_string(sb.join("data/spinbotdata.txt")).unwrap();
    let data_lines: Vec<&str> = good.lines().filter(|l| !l.starts_with('#')).collect();
    let header: Vec<&str> = good.lines().filter(|l| l.starts_with('#')).collect();
    let header_len = header.len();
    let with_lines = |lines: &[String]| {
        let mut text = header.join("\n");
        text.push('\n');
        text.push_str(&lines.join("\n"));
        text.push('\n');
        text
    };
    let lines: Vec<String> = data_lines.iter().map(|s| s.to_string()).collect();
    // The data rows with token `col` of row `row` replaced.
    let with_token = |row: usize, col: usize, token: &str| {
        let mut edited = lines.clone();
        let mut tokens: Vec<&str> = lines[row].split_whitespace().collect();
        tokens[col] = token;
        edited[row] = tokens.join(" ");
        edited
    };

    let mut cases: Vec<(&str, String, Vec<String>)> = Vec::new();
    cases.push(("empty", String::new(), vec!["empty".into()]));
    cases.push((
        "eleven-rows",
        with_lines(&lines[..11]),
        vec!["11".into(), "12".into()],
    ));
    let mut ragged = lines.clone();
    let cut: Vec<&str> = ragged[4].split_whitespace().collect();
    ragged[4] = cut[..cut.len() - 1].join(" ");
    cases.push((
        "ragged",
        with_lines(&ragged),
        vec![format!(":{}:", header_len + 5)],
    ));
    cases.push((
        "not-a-number",
        with_lines(&with_token(2, 3, "1.0x")),
        vec![format!(":{}:", header_len + 3), "1.0x".into()],
    ));
    cases.push((
        "infinity",
        with_lines(&with_token(10, 5, "inf")),
        vec![format!(":{}:", header_len + 11), "inf".into()],
    ));
    cases.push((
        "nan",
        with_lines(&with_token(7, 0, "NaN")),
        vec![format!(":{}:1", header_len + 8), "NaN".into()],
    ));

    for (name, text, expected) in cases {
        let path = sb.join(format!("{name}.txt"));
        fs::write(&path, text).unwrap();
        let out = report(&sb, &path);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: the run should fail");
        assert!(
            stderr.contains(&format!("{name}.txt")),
            "{name}: names the file: {stderr}"
        );
        for e in expected {
            assert!(
                stderr.contains(&e),
                "{name}: error should mention `{e}`: {stderr}"
            );
        }
        assert!(before == book_state(&sb), "{name}: the book changed");
    }

    let out = report(&sb, &sb.join("missing.txt"));
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.txt"));
    assert!(before == book_state(&sb), "missing file: the book changed");
}

#[test]
fn a_cache_that_cannot_be_written_is_a_note_not_an_error() {
    let sb = sandbox("cache-unwritable");
    let blocker = sb.join("not-a-directory");
    fs::write(&blocker, "a file where the cache's directory should be").unwrap();
    let data = sb.join("data/spinbotdata.txt");
    for _ in 0..2 {
        let out = common::run(
            common::xtask(&sb)
                .args(["report", "--book"])
                .arg(sb.join("book"))
                .arg("--spinbot-data")
                .arg(&data)
                .env(common::CACHE_VARIABLE, &blocker),
        );
        assert_success(&out);
        let err = common::stderr(&out);
        let note = "note: the stages' outputs are not kept for the next run";
        assert_eq!(err.matches(note).count(), 1, "said once: {err}");
        assert_eq!(loaded_stages(&out), Vec::<String>::new());
        common::consistent_pair(&sb);
    }
}

#[test]
fn a_closed_standard_output_does_not_stop_the_run() {
    let sb = sandbox("closed-stdout");
    let mut child = common::xtask(&sb)
        .args(["report", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(sb.join("data/spinbotdata.txt"))
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("xtask runs");
    // As `cargo xtask report | head -1` would: every later line meets a closed pipe.
    drop(child.stdout.take());
    let out = common::wait_bounded(child);
    assert_success(&out);
    common::consistent_pair(&sb);
    assert!(sb.join("book/build/index.html").is_file());
}
