//! `cargo xtask report --watch`: the served book follows a changed chapter,
//! and a failed rebuild keeps the previous book and shows its error in the
//! page. Every wait is bounded.

mod common;

use common::browser::dom_after_script_with;
use common::sandbox;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the first build and each rebuild may take.
const BUILD_TIMEOUT: Duration = Duration::from_secs(120);

/// Kills the watching process when the test ends, passed or failed.
struct Watcher(Child);

impl Drop for Watcher {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `GET path` from the server; the body of the answer.
fn get(port: u16, path: &str) -> String {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("the server answers");
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    write!(stream, "GET {path} HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
    let mut answer = String::new();
    stream.read_to_string(&mut answer).unwrap();
    answer
        .split_once("\r\n\r\n")
        .map(|(_, body)| body.to_string())
        .unwrap_or_default()
}

/// The server's build state.
fn state(port: u16) -> serde_json::Value {
    serde_json::from_str(&get(port, "/__watch")).expect("the state is JSON")
}

/// Waits until the build state reaches `version`.
fn wait_for_version(port: u16, version: u64) -> serde_json::Value {
    let start = Instant::now();
    loop {
        let s = state(port);
        if s["version"].as_u64() >= Some(version) {
            return s;
        }
        assert!(
            start.elapsed() < BUILD_TIMEOUT,
            "no rebuild {version} within {BUILD_TIMEOUT:?}: {s}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
#[ignore = "needs Chromium (.ci/run installs it)"]
fn watch_rebuilds_a_changed_chapter_and_shows_a_failed_rebuild_in_the_page() {
    let sb = sandbox("watch");
    let child = common::xtask(&sb)
        .args(["report", "--watch", "--port", "0", "--book"])
        .arg(sb.join("book"))
        .arg("--spinbot-data")
        .arg(sb.join("data/spinbotdata.txt"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("xtask runs");
    let mut watcher = Watcher(child);
    let stdout = watcher.0.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let prefix = "serving the book at http://127.0.0.1:";
    let port: u16 = loop {
        let line = rx
            .recv_timeout(BUILD_TIMEOUT)
            .expect("the watcher says where it serves");
        if let Some(rest) = line.strip_prefix(prefix) {
            break rest.split('/').next().unwrap().parse().unwrap();
        }
    };
    let first = state(port);
    assert_eq!(first["version"], 1, "{first}");
    assert!(first["error"].is_null(), "the first build failed: {first}");
    let page = get(port, "/dmp.html");
    assert!(page.contains("Dynamic Movement Primitives") && page.contains("/__watch"));

    // A chapter changes: the served page follows.
    let chapter = sb.join("book/src/dmp.md");
    let original = std::fs::read_to_string(&chapter).unwrap();
    let marker = "A paragraph the watcher must pick up.";
    std::fs::write(&chapter, format!("{original}\n{marker}\n")).unwrap();
    let second = wait_for_version(port, 2);
    assert!(second["error"].is_null(), "the rebuild failed: {second}");
    assert!(get(port, "/dmp.html").contains(marker));

    // A broken chapter: the previous book stays, and the page says why.
    std::fs::write(
        &chapter,
        format!("{original}\n{marker} {{{{res no.such.key}}}}\n"),
    )
    .unwrap();
    let third = wait_for_version(port, 3);
    let error = third["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error: {third}"));
    assert!(
        error.contains("no.such.key") && error.contains("dmp.md"),
        "{error}"
    );
    assert!(get(port, "/dmp.html").contains(marker));
    let dom = dom_after_script_with(&format!("http://127.0.0.1:{port}/dmp.html"), &[]);
    let banner = dom
        .split_once("id=\"watch-error\"")
        .map(|(_, rest)| rest)
        .unwrap_or_else(|| panic!("the page shows no error banner:\n{dom}"));
    assert!(banner.contains("no.such.key"), "{banner}");
    drop(watcher);
}
