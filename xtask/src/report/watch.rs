//! `cargo xtask report --watch`: a preview that follows every change.
//!
//! The book is built once, then served at `http://127.0.0.1:PORT/`. Every
//! half second the inputs are looked at (the library `src/`, the `xtask/`
//! sources, `data/`, the data file, `report.toml`, `bench/bench.json`, and
//! the book's sources, theme and `book.toml`); when one changed, the report
//! is rebuilt by a fresh `cargo xtask report` (through cargo when Rust code
//! changed, so the new code is compiled). Each served page carries a small
//! script that asks the server for the build's state every second: after a
//! successful rebuild the page reloads, after a failed one it shows the
//! error in a banner above the previous book, which stays served as it was.
//! The files of the book are not changed by any of this: the script is
//! added to pages as they are sent.

use crate::bench::file::BENCH_FILE;
use crate::book::preprocess::GENERATED;
use crate::book::publish::{BOOK_TOML, BookDirs};
use crate::report::Options;
use crate::report::config::REPORT_TOML;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

/// How often the inputs are looked at.
const POLL: Duration = Duration::from_millis(500);

/// At most this many looks wait for the inputs to stop changing.
const SETTLE_LOOKS: usize = 20;

/// How often a page asks for the build's state, in milliseconds.
const PAGE_POLL_MS: u32 = 1000;

/// The path pages poll; not a file of the book.
const STATE_PATH: &str = "/__watch";

/// A request's head may not be longer than this.
const MAX_REQUEST_HEAD: usize = 16 * 1024;

/// A client has this long to send its request.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);

/// What the pages are told: the build's number and, if it failed, why.
#[derive(Debug, Clone, Default)]
struct State {
    /// Increases with every finished rebuild, successful or not.
    version: u64,
    /// The error of the last rebuild; `None` when it succeeded.
    error: Option<String>,
}

/// Builds, serves on `port` and rebuilds on every change, until stopped.
/// Paths are resolved once, at the start: the workspace `root`, the book,
/// and the data file as `cargo xtask report` would take them.
pub fn run(root: &Path, args: &Options, port: u16) -> Result<()> {
    let args = &absolute_paths(args)?;
    let book = args.book.clone().unwrap_or_else(|| root.join("book"));
    let dirs = BookDirs::new(&book);
    let listener = TcpListener::bind(("127.0.0.1", port)).with_context(|| {
        format!("cannot serve the book on 127.0.0.1:{port} (is it in use? pass --port)")
    })?;
    let address = listener.local_addr()?;
    let state = Arc::new(Mutex::new(State::default()));
    let config = crate::report::config::Config::from_file(&root.join(REPORT_TOML))?;
    let data = crate::report::stages::Inputs::resolve(root, args, &config).spinbot_path;
    let inputs = Inputs::new(root, &dirs, &data);

    let mut seen = inputs.fingerprint();
    rebuild(root, args, false, &state);
    {
        let state = Arc::clone(&state);
        let build = dirs.build();
        std::thread::spawn(move || serve(&listener, &build, &state));
    }
    crate::report::say(format_args!(
        "serving the book at http://{address}/ (rebuilt on every change; Ctrl-C stops)"
    ));

    // Runs until the user stops it.
    loop {
        std::thread::sleep(POLL);
        let now = inputs.fingerprint();
        if now == seen {
            continue;
        }
        // Let an editor finish writing: wait until two looks agree, but
        // rebuild anyway after SETTLE_LOOKS if something keeps changing.
        let mut settled = now;
        for _ in 0..SETTLE_LOOKS {
            std::thread::sleep(POLL);
            let again = inputs.fingerprint();
            if again == settled {
                break;
            }
            settled = again;
        }
        let code_changed = changed(&seen, &settled).iter().any(|p| inputs.is_code(p));
        for path in changed(&seen, &settled) {
            crate::report::say(format_args!("changed: {}", path.display()));
        }
        rebuild(root, args, code_changed, &state);
        seen = inputs.fingerprint();
    }
}

/// Runs the report in a new process and records how it went. With
/// `compile`, through `cargo run`, which first rebuilds the xtask.
fn rebuild(root: &Path, args: &Options, compile: bool, state: &Mutex<State>) {
    let mut command = if compile {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut c = Command::new(cargo);
        c.args(["run", "--quiet", "--package", "xtask", "--"]);
        c
    } else {
        match std::env::current_exe() {
            Ok(exe) => Command::new(exe),
            Err(e) => {
                record(state, Some(format!("cannot find the xtask program: {e}")));
                return;
            }
        }
    };
    command
        .current_dir(root)
        .arg("report")
        .args(report_args(args))
        .stdin(Stdio::null())
        .stdout(Stdio::inherit())
        .stderr(Stdio::piped());
    let outcome = command.output();
    let error = match outcome {
        Ok(out) if out.status.success() => None,
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr).trim().to_string();
            eprintln!("{stderr}");
            Some(if stderr.is_empty() {
                format!("the report exited with {}", out.status)
            } else {
                stderr
            })
        }
        Err(e) => Some(format!("cannot run the report: {e}")),
    };
    match &error {
        None => crate::report::say(format_args!("rebuilt; open pages reload")),
        Some(_) => crate::report::say(format_args!(
            "the rebuild failed; open pages show why, above the previous book"
        )),
    }
    record(state, error);
}

fn record(state: &Mutex<State>, error: Option<String>) {
    let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
    s.version += 1;
    s.error = error;
}

/// The options with every path absolute (relative ones are the caller's),
/// so a child run in the workspace means the same files.
fn absolute_paths(args: &Options) -> Result<Options> {
    let absolute = |p: &Option<PathBuf>| -> Result<Option<PathBuf>> {
        p.as_ref()
            .map(|p| std::path::absolute(p).with_context(|| format!("resolving {}", p.display())))
            .transpose()
    };
    Ok(Options {
        spinbot_data: absolute(&args.spinbot_data)?,
        book: absolute(&args.book)?,
        name: args.name.clone(),
        surname: args.surname.clone(),
        student_id: args.student_id.clone(),
        pdf: args.pdf,
        chromium_timeout: args.chromium_timeout,
        no_wait: args.no_wait,
        recompute: args.recompute,
        cache_off: args.cache_off,
    })
}

/// The arguments that give the child the same report, without `--watch`.
fn report_args(args: &Options) -> Vec<OsString> {
    let mut out: Vec<OsString> = Vec::new();
    for (flag, path) in [
        ("--spinbot-data", &args.spinbot_data),
        ("--book", &args.book),
    ] {
        if let Some(p) = path {
            out.push(flag.into());
            out.push(p.clone().into());
        }
    }
    out.push("--chromium-timeout".into());
    out.push(args.chromium_timeout.to_string().into());
    for (flag, value) in [
        ("--name", &args.name),
        ("--surname", &args.surname),
        ("--student-id", &args.student_id),
    ] {
        if let Some(v) = value {
            out.push(flag.into());
            out.push(v.into());
        }
    }
    if args.pdf {
        out.push("--pdf".into());
    }
    if args.recompute {
        out.push("--recompute".into());
    }
    out
}

/// What tells a watched file's versions apart: its modification time and
/// length, and on Unix its inode and status-change time, which every write
/// moves (an edit in place that keeps the length and puts the modification
/// time back still changes it, and a file replaced by a rename has a new
/// inode).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    modified: SystemTime,
    len: u64,
    inode: u64,
    changed: (i64, i64),
}

impl Stamp {
    fn of(meta: &std::fs::Metadata) -> Stamp {
        #[cfg(unix)]
        let (inode, changed) = {
            use std::os::unix::fs::MetadataExt;
            (meta.ino(), (meta.ctime(), meta.ctime_nsec()))
        };
        #[cfg(not(unix))]
        let (inode, changed) = (0, (0, 0));
        Stamp {
            modified: meta.modified().unwrap_or(SystemTime::UNIX_EPOCH),
            len: meta.len(),
            inode,
            changed,
        }
    }
}

/// The [`Stamp`] of every watched file.
type Fingerprint = BTreeMap<PathBuf, Stamp>;

/// Paths whose entries differ between two fingerprints.
fn changed(before: &Fingerprint, after: &Fingerprint) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = after
        .iter()
        .filter(|(p, v)| before.get(*p) != Some(*v))
        .map(|(p, _)| p.clone())
        .collect();
    paths.extend(before.keys().filter(|p| !after.contains_key(*p)).cloned());
    paths
}

/// What the report is built from.
struct Inputs {
    /// Directories watched with everything below them.
    trees: Vec<PathBuf>,
    /// Single files.
    files: Vec<PathBuf>,
    /// Below these nothing is watched: the report writes them.
    skipped: Vec<PathBuf>,
    /// Rust code: a change needs a new xtask.
    code: Vec<PathBuf>,
}

impl Inputs {
    fn new(root: &Path, dirs: &BookDirs, data: &Path) -> Inputs {
        let code = vec![root.join("src"), root.join("xtask")];
        Inputs {
            trees: vec![
                root.join("src"),
                root.join("xtask/src"),
                root.join("data"),
                dirs.root.join("src"),
                dirs.root.join("theme"),
            ],
            files: vec![
                root.join(REPORT_TOML),
                root.join(BENCH_FILE),
                root.join("Cargo.toml"),
                root.join("xtask/Cargo.toml"),
                dirs.root.join(BOOK_TOML),
                data.to_path_buf(),
            ],
            skipped: vec![dirs.root.join("src").join(GENERATED)],
            code,
        }
    }

    fn is_code(&self, path: &Path) -> bool {
        self.code.iter().any(|c| path.starts_with(c))
            && path.extension().is_some_and(|e| e == "rs" || e == "toml")
    }

    fn fingerprint(&self) -> Fingerprint {
        let mut out = Fingerprint::new();
        let mut add = |path: &Path| {
            if let Ok(meta) = std::fs::metadata(path)
                && meta.is_file()
            {
                out.insert(path.to_path_buf(), Stamp::of(&meta));
            }
        };
        for file in &self.files {
            add(file);
        }
        let mut stack: Vec<PathBuf> = self.trees.clone();
        while let Some(dir) = stack.pop() {
            if self.skipped.iter().any(|s| dir.starts_with(s)) {
                continue;
            }
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                match entry.file_type() {
                    Ok(t) if t.is_dir() => stack.push(path),
                    Ok(t) if t.is_file() => add(&path),
                    _ => {}
                }
            }
        }
        out
    }
}

/// Answers requests until the listener fails, one thread per connection.
fn serve(listener: &TcpListener, build: &Path, state: &Arc<Mutex<State>>) {
    for stream in listener.incoming().flatten() {
        let build = build.to_path_buf();
        let state = Arc::clone(state);
        std::thread::spawn(move || {
            // A client that goes away mid-answer is not an error of ours.
            let _ = answer(stream, &build, &state);
        });
    }
}

fn answer(mut stream: TcpStream, build: &Path, state: &Mutex<State>) -> std::io::Result<()> {
    stream.set_read_timeout(Some(REQUEST_TIMEOUT))?;
    let mut reader = BufReader::new((&stream).take(MAX_REQUEST_HEAD as u64));
    let mut request_line = String::new();
    reader.read_line(&mut request_line)?;
    // The headers are not needed; read them so the client sees its request taken.
    let mut line = String::new();
    while reader.read_line(&mut line)? > 2 {
        line.clear();
    }
    let mut words = request_line.split_whitespace();
    let (method, target) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
    if method != "GET" && method != "HEAD" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET only\n",
        );
    }
    let path = target.split(['?', '#']).next().unwrap_or("/");
    if path == STATE_PATH {
        let s = state.lock().unwrap_or_else(|p| p.into_inner()).clone();
        return respond(
            &mut stream,
            "200 OK",
            "application/json",
            state_json(&s).as_bytes(),
        );
    }
    let version = state.lock().unwrap_or_else(|p| p.into_inner()).version;
    let Some(file) = local_file(build, path) else {
        return respond(&mut stream, "400 Bad Request", "text/plain", b"bad path\n");
    };
    match std::fs::read(&file) {
        Ok(bytes) => {
            let kind = content_type(&file);
            if kind.starts_with("text/html") {
                let page = with_reload_script(&String::from_utf8_lossy(&bytes), version);
                respond(&mut stream, "200 OK", kind, page.as_bytes())
            } else {
                respond(&mut stream, "200 OK", kind, &bytes)
            }
        }
        Err(_) => {
            let page = with_reload_script(
                "<!doctype html><html><head><meta charset=\"utf-8\"><title>Not built</title></head>\
                 <body><p>This page is not in the book (yet). It reloads when a build succeeds.</p></body></html>",
                version,
            );
            respond(
                &mut stream,
                "404 Not Found",
                "text/html; charset=utf-8",
                page.as_bytes(),
            )
        }
    }
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

/// The file under `build` a request path names, `index.html` for a
/// directory; `None` for a path that would leave the build directory.
fn local_file(build: &Path, path: &str) -> Option<PathBuf> {
    let decoded = percent_decode(path)?;
    let mut file = build.to_path_buf();
    for component in Path::new(decoded.trim_start_matches('/')).components() {
        match component {
            Component::Normal(part) => file.push(part),
            Component::CurDir => {}
            _ => return None,
        }
    }
    if file.is_dir() {
        file.push("index.html");
    }
    Some(file)
}

/// `%20` → ` `; `None` for a malformed escape or text that is not UTF-8.
fn percent_decode(path: &str) -> Option<String> {
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "js" => "text/javascript; charset=utf-8",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "woff2" => "font/woff2",
        "woff" => "font/woff",
        "ttf" => "font/ttf",
        "csv" => "text/csv; charset=utf-8",
        "pdf" => "application/pdf",
        "txt" | "bib" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// The state as the pages read it: `{"version":3,"error":null}`.
fn state_json(s: &State) -> String {
    let error = match &s.error {
        Some(e) => serde_json::Value::String(e.clone()).to_string(),
        None => "null".to_string(),
    };
    format!("{{\"version\":{},\"error\":{error}}}", s.version)
}

/// The page, served from build `version`, with the script that reloads it
/// after a later successful build and shows a failed build's error, added
/// before `</body>` (or at the end).
fn with_reload_script(page: &str, version: u64) -> String {
    let script = format!(
        r#"<script>
(() => {{
  const loaded = {version};
  const banner = text => {{
    let b = document.getElementById("watch-error");
    if (text === null) {{ if (b) b.remove(); return; }}
    if (!b) {{
      b = document.createElement("pre");
      b.id = "watch-error";
      b.setAttribute("role", "alert");
      b.style.cssText = "position:fixed;top:0;left:0;right:0;z-index:1000;margin:0;padding:1em;" +
        "max-height:50vh;overflow:auto;white-space:pre-wrap;background:#8b0000;color:#fff;font:13px/1.4 monospace";
      document.body.prepend(b);
    }}
    b.textContent = "The last rebuild failed; below is the previous book.\n\n" + text;
  }};
  const poll = async () => {{
    try {{
      const state = await (await fetch("{STATE_PATH}", {{ cache: "no-store" }})).json();
      if (state.version !== loaded && state.error === null) {{ location.reload(); return; }}
      banner(state.error);
    }} catch (e) {{}}
    setTimeout(poll, {PAGE_POLL_MS});
  }};
  poll();
}})();
</script>
"#
    );
    match page.rfind("</body>") {
        Some(at) => format!("{}{script}{}", &page[..at], &page[at..]),
        None => format!("{page}{script}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_paths_stay_inside_the_build() {
        let build = Path::new("/book/build");
        assert_eq!(
            local_file(build, "/generated/a%20b.svg"),
            Some(PathBuf::from("/book/build/generated/a b.svg"))
        );
        assert_eq!(local_file(build, "/../secret"), None);
        assert_eq!(local_file(build, "/a/%2e%2e/%2e%2e/x"), None);
        assert_eq!(local_file(build, "/%zz"), None);
    }

    #[test]
    fn pages_get_the_script_before_the_end_of_their_body() {
        let page = with_reload_script("<html><body><p>x</p></body></html>", 7);
        assert!(page.ends_with("</script>\n</body></html>"), "{page}");
        assert!(page.contains(STATE_PATH) && page.contains("const loaded = 7;"));
    }

    #[test]
    fn the_state_is_json_with_the_error_escaped() {
        let s = State {
            version: 2,
            error: Some("line \"3\"\nbad".into()),
        };
        let v: serde_json::Value = serde_json::from_str(&state_json(&s)).unwrap();
        assert_eq!(v["version"], 2);
        assert_eq!(v["error"], "line \"3\"\nbad");
        let ok: serde_json::Value = serde_json::from_str(&state_json(&State::default())).unwrap();
        assert!(ok["error"].is_null());
    }

    #[cfg(unix)]
    #[test]
    fn an_edit_in_place_that_keeps_length_and_mtime_is_seen() {
        let dir = std::env::temp_dir().join(format!("xtask-watch-stamp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("chapter.md");
        std::fs::write(&path, "one").unwrap();
        let meta = std::fs::metadata(&path).unwrap();
        let before = Stamp::of(&meta);
        // The status-change time has a clock tick's resolution.
        std::thread::sleep(Duration::from_millis(20));
        std::fs::write(&path, "two").unwrap();
        std::fs::File::options()
            .write(true)
            .open(&path)
            .unwrap()
            .set_modified(meta.modified().unwrap())
            .unwrap();
        let after = Stamp::of(&std::fs::metadata(&path).unwrap());
        assert_eq!((after.modified, after.len), (before.modified, before.len));
        assert_ne!(after, before);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn changes_are_listed_and_code_is_told_apart() {
        let stamp = |len| Stamp {
            modified: SystemTime::UNIX_EPOCH,
            len,
            inode: 1,
            changed: (0, 0),
        };
        let before = Fingerprint::from([
            (PathBuf::from("src/a.rs"), stamp(1)),
            (PathBuf::from("book/src/x.md"), stamp(1)),
        ]);
        let after = Fingerprint::from([
            (PathBuf::from("src/a.rs"), stamp(2)),
            (PathBuf::from("book/src/y.md"), stamp(1)),
        ]);
        let mut c = changed(&before, &after);
        c.sort();
        assert_eq!(
            c,
            vec![
                PathBuf::from("book/src/x.md"),
                PathBuf::from("book/src/y.md"),
                PathBuf::from("src/a.rs")
            ]
        );
        let args = Options {
            spinbot_data: Some("data/spinbotdata.txt".into()),
            recompute: true,
            ..Default::default()
        };
        let root = Path::new("/ws");
        let inputs = Inputs::new(root, &BookDirs::new(root.join("book")), Path::new("d.txt"));
        assert!(inputs.is_code(Path::new("/ws/src/a.rs")));
        assert!(!inputs.is_code(Path::new("/ws/book/src/x.md")));
        let child = report_args(&args);
        let data = child.iter().position(|a| a == "--spinbot-data");
        assert_eq!(
            data.and_then(|i| child.get(i + 1)),
            Some(&OsString::from("data/spinbotdata.txt"))
        );
        assert!(child.iter().any(|a| a == "--recompute"));
        assert!(!child.iter().any(|a| a == "--pdf"));
    }
}
