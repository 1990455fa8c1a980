//! Sandboxes for the end-to-end tests: a self-contained copy of the
//! workspace under the target directory, in which `cargo xtask report` runs,
//! so the real book is never touched and the real workspace's `report.toml`
//! and `bench/bench.json` are never read.
#![allow(dead_code)]

pub mod browser;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Longest a report run may take in a test before it counts as hung
/// (a warm run takes about a second; the machine may be busy).
pub const RUN_LIMIT: Duration = Duration::from_secs(120);

/// The file holding a run's id in `generated/` and in `build/`, and the
/// book's directory of the runs' own directories.
pub use xtask::book::publish::{RUN_ID_FILE, STAGE};

/// The measurements a sandbox's appendix is built from: a fixed copy of
/// `bench/bench.json` (see `tests/fixtures/README.md`), so the sandbox's book
/// stays the same when the bench is run again.
pub const BENCH_FIXTURE: &str = "tests/fixtures/bench.json";

/// The root of the real workspace, which the sandboxes copy their sources from.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Copies the tree `from` to `to`, leaving out entries named in `skip`
/// (a book's sources are copied with `xtask::book::publish::copy_sources`).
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

/// A fresh workspace in `target/tmp/NAME`: copies of `book/`, `src/` and
/// `data/`, the measurements of [`BENCH_FIXTURE`] as `bench/bench.json`, and
/// a `Cargo.toml` with `[workspace]` beside an `xtask/` directory, which
/// makes it the workspace root of a run started inside it (see [`xtask`]).
/// It has no `report.toml`: every setting is at its default unless a test
/// writes one.
pub fn sandbox(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = fs::remove_dir_all(&dir);
    let ws = workspace();
    xtask::book::publish::copy_sources(&ws.join("book"), &dir.join("book")).unwrap();
    copy_dir(&ws.join("src"), &dir.join("src"), &[]);
    copy_dir(&ws.join("data"), &dir.join("data"), &[]);
    fs::create_dir_all(dir.join("bench")).unwrap();
    fs::copy(ws.join(BENCH_FIXTURE), dir.join("bench/bench.json")).unwrap();
    fs::write(
        dir.join("Cargo.toml"),
        "[workspace]\nmembers = [\"xtask\"]\n",
    )
    .unwrap();
    fs::create_dir_all(dir.join("xtask")).unwrap();
    dir
}

/// The xtask under test, to run inside `dir` (the sandbox or a directory
/// below it), whose workspace root is then the sandbox's. The stages'
/// outputs are kept in the sandbox's own [`CACHE`] directory, so a test's
/// first run computes every stage, whatever other tests ran before.
pub fn xtask(dir: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xtask"));
    command.current_dir(dir);
    let sandbox = dir
        .ancestors()
        .find(|d| d.join("xtask").is_dir() && d.join("Cargo.toml").is_file())
        .unwrap_or(dir);
    command.env(CACHE_VARIABLE, sandbox.join(CACHE));
    command
}

/// The directory of a sandbox that its runs keep their stages' outputs in.
pub const CACHE: &str = "stage-cache";

/// The variable that names it to the xtask.
pub use xtask::report::cache::CACHE_DIR_VARIABLE as CACHE_VARIABLE;

/// The note on the timing line of a stage whose outputs were loaded.
pub use xtask::report::cache::LOADED_NOTE;

/// The stages whose timing lines in `out` carry [`LOADED_NOTE`].
pub fn loaded_stages(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.strip_suffix(LOADED_NOTE))
        .filter_map(|l| {
            l.trim()
                .rsplit_once("  ")
                .map(|(name, _)| name.trim().to_string())
        })
        .collect()
}

pub fn report(sandbox: &Path, data: &Path) -> Output {
    report_with(sandbox, data, &[])
}

/// `cargo xtask report` on the sandbox with extra arguments.
pub fn report_with(sandbox: &Path, data: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&std::ffi::OsStr> = vec!["report".as_ref(), "--book".as_ref()];
    let book = sandbox.join("book");
    args.push(book.as_os_str());
    args.push("--spinbot-data".as_ref());
    args.push(data.as_os_str());
    args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
    run(xtask(sandbox).args(args))
}

/// Runs `command` to its end with captured output; a run longer than
/// [`RUN_LIMIT`] is killed and fails the test as a hang.
pub fn run(command: &mut Command) -> Output {
    let child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("xtask runs");
    wait_bounded(child)
}

/// Waits for `child` at most [`RUN_LIMIT`], collecting its output.
pub fn wait_bounded(mut child: std::process::Child) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().expect("waiting works").is_some() {
            return child.wait_with_output().expect("output is collected");
        }
        if start.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output is collected");
            panic!(
                "the run hung ({} s):\n{}\n{}",
                RUN_LIMIT.as_secs(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The run id in `book/build/` and `book/src/generated/` after checking
/// that both are there, from the same run, and that no staging is left.
pub fn consistent_pair(sandbox: &Path) -> String {
    let book = sandbox.join("book");
    let build = fs::read_to_string(book.join("build").join(RUN_ID_FILE))
        .unwrap_or_else(|e| panic!("book/build/{RUN_ID_FILE}: {e}"));
    let generated = fs::read_to_string(book.join("src/generated").join(RUN_ID_FILE))
        .unwrap_or_else(|e| panic!("book/src/generated/{RUN_ID_FILE}: {e}"));
    assert_eq!(
        build, generated,
        "build/ and generated/ come from different runs"
    );
    // Nothing is staged but the published run, which `build` links to.
    let published: Vec<String> = fs::read_link(book.join("build"))
        .iter()
        .filter_map(|target| target.iter().nth(1))
        .map(|run| run.to_string_lossy().into_owned())
        .collect();
    let mut staged: Vec<String> = fs::read_dir(book.join(STAGE))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    staged.sort();
    assert_eq!(
        staged, published,
        "book/.stage holds more than the published run"
    );
    if let [run] = &published[..] {
        assert_eq!(run, build.trim(), "book/build links to another run's book");
    }
    // mdBook copies generated/ into the build: the copy is the same run's.
    assert_eq!(
        fs::read(book.join("build/generated/results.json")).unwrap(),
        fs::read(book.join("src/generated/results.json")).unwrap(),
        "the built book shows other results than generated/ holds"
    );
    build.trim().to_string()
}

/// The run id a successful run reports on its `run` line.
pub fn reported_run(out: &Output) -> Option<String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.trim().strip_prefix("run").map(|id| id.trim().to_string()))
        .filter(|id| !id.is_empty())
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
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

pub fn book_state(sandbox: &Path) -> BookFiles {
    (
        snapshot(&sandbox.join("book/build")),
        snapshot(&sandbox.join("book/src/generated")),
    )
}

/// The files of `book/build/` and of `book/src/generated/`.
pub type BookFiles = (Snapshot, Snapshot);

/// [`book_state`] without the run ids, which differ between runs by design.
pub fn book_content(sandbox: &Path) -> BookFiles {
    let (mut build, mut generated) = book_state(sandbox);
    for files in [&mut build, &mut generated] {
        files.retain(|path, _| path.file_name().is_none_or(|n| n != RUN_ID_FILE));
    }
    (build, generated)
}

pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "report failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
