//! One render path: the book that the mdBook CLI builds, running our
//! preprocessor as the command declared in `book.toml`, is the book that
//! `cargo xtask report` builds in-process, page for page.

mod common;

use common::{assert_success, report, sandbox, snapshot};
use mdbook_driver::MDBook;
use std::fs;

/// The file the report's publish step writes its run id into (not a page).
const RUN_ID_FILE: &str = ".run-id";

/// The command `book.toml` declares for the preprocessor.
const DECLARED: &str = "command = \"cargo xtask mdbook-preprocessor\"";

#[test]
fn the_command_preprocessor_renders_the_same_pages_as_the_report() {
    let sb = sandbox("render-paths");
    assert_success(&report(&sb, &sb.join("data/spinbotdata.txt")));

    // The CLI's path: mdBook runs the declared command, here the xtask
    // binary under test (`cargo xtask` would build the workspace's own).
    let toml_path = sb.join("book/book.toml");
    let toml = fs::read_to_string(&toml_path).unwrap();
    assert!(
        toml.contains(DECLARED),
        "book.toml no longer declares {DECLARED}"
    );
    let command = format!(
        "command = \"{} mdbook-preprocessor\"",
        env!("CARGO_BIN_EXE_xtask")
    );
    fs::write(&toml_path, toml.replace(DECLARED, &command)).unwrap();
    // The CLI builds where book.toml says, beside the report's build, which
    // it leaves as it was: its PDFs and run id stay.
    let published = snapshot(&sb.join("book/build"));
    let book = MDBook::load(sb.join("book")).unwrap();
    let cli_build = sb.join("book").join(xtask::book::publish::MDBOOK_BUILD);
    assert_eq!(book.build_dir_for("html"), cli_build);
    book.build()
        .unwrap_or_else(|e| panic!("the command preprocessor failed: {e:#}"));
    assert!(
        snapshot(&sb.join("book/build")) == published,
        "mdbook build changed the published book"
    );

    let mut in_process = snapshot(&sb.join("book/build"));
    // The publish step marks its build with the run's id; that file is no page.
    in_process.remove(std::path::Path::new(RUN_ID_FILE));
    let cli = snapshot(&cli_build);
    assert!(in_process.keys().any(|p| p.ends_with("promp.html")));
    let only = |a: &common::Snapshot, b: &common::Snapshot| -> Vec<String> {
        a.keys()
            .filter(|p| !b.contains_key(*p))
            .map(|p| p.display().to_string())
            .collect()
    };
    let differing: Vec<String> = in_process
        .iter()
        .filter(|(path, bytes)| cli.get(*path).is_some_and(|b| b != *bytes))
        .map(|(path, _)| path.display().to_string())
        .collect();
    assert!(
        differing.is_empty()
            && only(&in_process, &cli).is_empty()
            && only(&cli, &in_process).is_empty(),
        "the CLI's path renders the book differently: files that differ {differing:?}, \
         only in the report's build {:?}, only in the CLI's build {:?}",
        only(&in_process, &cli),
        only(&cli, &in_process)
    );
}
