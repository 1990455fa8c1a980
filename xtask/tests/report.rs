//! End-to-end tests of `cargo xtask report`: reproducible output (apart
//! from each run's id), and bad input that fails with a clear error while
//! leaving the previous book intact.

mod common;

use common::{assert_success, book_content, book_state, report, sandbox};
use std::fs;
use std::path::Path;

#[test]
fn two_runs_give_byte_identical_files_and_book() {
    let sb = sandbox("identical");
    let data = sb.join("data/spinbotdata.txt");
    let first = report(&sb, &data);
    assert_success(&first);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        stdout.contains("book/build/index.html"),
        "last line names the book: {stdout}"
    );
    let before = book_content(&sb);
    assert!(before.0.contains_key(Path::new("index.html")));
    assert!(before.0.contains_key(Path::new("print.html")));
    assert!(before.1.contains_key(Path::new("results.json")));
    assert_success(&report(&sb, &data));
    let after = book_content(&sb);
    assert_eq!(
        before.0.keys().collect::<Vec<_>>(),
        after.0.keys().collect::<Vec<_>>()
    );
    for (path, bytes) in &before.0 {
        assert!(
            after.0[path] == *bytes,
            "book/build/{} differs between runs",
            path.display()
        );
    }
    for (path, bytes) in &before.1 {
        assert!(
            after.1[path] == *bytes,
            "generated/{} differs between runs",
            path.display()
        );
    }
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
