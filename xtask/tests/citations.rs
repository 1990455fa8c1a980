//! Citations end to end: every `{{cite …}}` of the book resolves to an entry
//! of the References chapter, and an unknown key stops the build with its
//! chapter, line and column, leaving the previous book as it was.

mod common;

use common::{assert_success, book_state, report, sandbox};
use std::fs;

#[test]
fn an_unknown_citation_key_fails_naming_chapter_and_line() {
    let sb = sandbox("citations");
    let data = sb.join("data/spinbotdata.txt");
    assert_success(&report(&sb, &data));
    let before = book_state(&sb);

    let references = fs::read_to_string(sb.join("book/build/references.html")).unwrap();
    let promp = fs::read_to_string(sb.join("book/build/promp.html")).unwrap();
    for key in ["paraschos2013", "paraschos2018"] {
        assert!(
            promp.contains(&format!("href=\"references.html#ref-{key}\"")),
            "the ProMP chapter does not cite {key}"
        );
        assert!(
            references.contains(&format!("id=\"ref-{key}\"")),
            "the References chapter lacks {key}"
        );
    }

    let chapter = sb.join("book/src/dmp.md");
    let mut text = fs::read_to_string(&chapter).unwrap();
    text.push_str("\nAs shown {{cite nobody1999}}.\n");
    let line = text.lines().count();
    fs::write(&chapter, text).unwrap();
    let out = report(&sb, &data);
    assert!(
        !out.status.success(),
        "a build citing an unknown key succeeded"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        // Column 10: after "As shown ".
        stderr.contains(&format!("(dmp.md:{line}:10)")) && stderr.contains("no entry `nobody1999`"),
        "the error does not name the chapter, line, column and key: {stderr}"
    );
    assert!(
        book_state(&sb) == before,
        "a failed build changed the book or its generated files"
    );
}
