//! Sandboxes for the end-to-end tests: a copy of the book (and the `src/`
//! its chapters include code from) under the target directory, so the real
//! book is never touched.
#![allow(dead_code)]

pub mod browser;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

pub fn copy_dir(from: &Path, to: &Path, skip: &[&str]) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        if skip.iter().any(|s| name == *s) {
            continue;
        }
        let target = to.join(&name);
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target, skip);
        } else {
            fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// A fresh copy of `book/`, `src/` and `data/` in `target/xtask-tests/NAME`.
pub fn sandbox(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = fs::remove_dir_all(&dir);
    let ws = workspace();
    copy_dir(
        &ws.join("book"),
        &dir.join("book"),
        &["build", "generated", ".stage"],
    );
    copy_dir(&ws.join("src"), &dir.join("src"), &[]);
    copy_dir(&ws.join("data"), &dir.join("data"), &[]);
    dir
}

pub fn report(sandbox: &Path, data: &Path) -> Output {
    report_with(sandbox, data, &[])
}

/// `cargo xtask report` on the sandbox with extra arguments.
pub fn report_with(sandbox: &Path, data: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("report")
        .arg("--book")
        .arg(sandbox.join("book"))
        .arg("--spinbot-data")
        .arg(data)
        .args(extra)
        .output()
        .expect("xtask runs")
}

/// Files by their path relative to a directory, with their bytes.
pub type Snapshot = BTreeMap<PathBuf, Vec<u8>>;

/// Every file below `dir` with its bytes.
pub fn snapshot(dir: &Path) -> Snapshot {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.insert(
                    path.strip_prefix(dir).unwrap().to_path_buf(),
                    fs::read(&path).unwrap(),
                );
            }
        }
    }
    files
}

pub fn book_state(sandbox: &Path) -> (BTreeMap<PathBuf, Vec<u8>>, BTreeMap<PathBuf, Vec<u8>>) {
    (
        snapshot(&sandbox.join("book/build")),
        snapshot(&sandbox.join("book/src/generated")),
    )
}

pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "report failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
